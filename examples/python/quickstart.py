#!/usr/bin/python3
"""Decompose a bundled scene, print its tile classes and save a picture.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/quickstart.py [OUT_DIR]
"""
import pathlib
import sys

import microtiles

here = pathlib.Path(__file__).resolve().parent
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "quickstart-out")
out.mkdir(parents=True, exist_ok=True)

scene = microtiles.Scene.load(here.parent.parent / "data/box_2x3x5.off")
print(scene)
d = microtiles.decompose(scene, r="1/4")  # r exact: "1/4", "0.25" or Fraction(1, 4)
print(d)
for c in d.classes:
    area = sum(d.instances[i].area for i in c.instances)
    print(f"class {c.id}: {c.kind}, {len(c.instances)} instances, area {area:g}")

corner = next(i for i in d.instances if i.kind == "discrete")
print(f"instance {corner.id}: |F_o| = {len(corner.motions)}; e.g. {d.motions[corner.motions[-1]]}")
print(f"tile mesh: V {d.V.shape} {d.V.dtype}, F {d.F.shape} {d.F.dtype}")

d.write(out / "box")                                      # decomposition.json, tiles.ply
d.render_png(out / "box.png", view="iso,top", size=(1200, 600))
print(f"wrote {out / 'box'} and {out / 'box.png'}")
