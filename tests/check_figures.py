#!/usr/bin/env python3
"""ctest paper_figures_small: runs paper_figures/make_figures.sh --small and checks its outputs.

    check_figures.py CLI OUTDIR

Checks
  * the script exits 0 and writes one PNG per scene (PNG signature, IHDR size 960x480 as requested
    with --size), and every image link of the generated README resolves to an existing file;
  * every table row matches its decomposition.json, counted here independently (classes by kind
    from the kinds of each class's instances, instances by kind, motions = stats.fo_motions), and
    the triangle column matches the triangles of data/SCENE.off read here;
  * hand-derived counts (r = 1/4 is smaller than half of every edge, so every face keeps a planar
    tile, every edge an extrusion tile between the tiles of its two end corners, every corner a
    discrete tile; unoriented convention: a convex and a concave 90-degree edge are congruent):
      - box_2x3x5: 6 faces, 12 edges, 8 corners, all faces / edges / corners congruent
        -> classes 1/1/1 (3), instances 6/12/8 (26)  [tests/test_engine.cpp, "box 2x3x5"];
      - exemplar (T prism = bar [0,3]x[0,1]x[0,1] + bump [1,2]x[0,1]x[1,2]): the T profile has
        8 vertices (6 convex, 2 concave) and 8 edges; faces = 8 side faces + front + back = 10
        -> 1 planar class of 10 instances; edges = 8 along y + 8 front + 8 back = 24, all 90-degree
        -> 1 extrusion class of 24 instances; the 6 convex profile vertices x 2 (y = 0, 1) = 12
        trihedral convex corners, congruent to each other and to nothing else -> one discrete
        class of exactly 12 instances, each of area 3 r^2 = 3/16 (three r x r squares).
        The 4 ends of the 2 concave edges give further discrete classes (not derived here);
      - l_prism (L profile: 6 vertices, 5 convex + 1 concave; 6 edges): faces 6 + top + bottom = 8
        -> 1 planar class of 8; edges 6 vertical + 6 top + 6 bottom = 18 -> 1 extrusion class of 18;
        5 x 2 = 10 convex corners -> one discrete class of exactly 10 (tests/test_engine.cpp).
"""

import json
import os
import re
import struct
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
KINDS = ("planar", "extrusion", "discrete")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAILED: " + what)


def off_triangles(path):
    with open(path) as f:
        tok = f.read().split()
    assert tok[0] == "OFF"
    nv, nf = int(tok[1]), int(tok[2])
    p, tris = 4 + 3 * nv, 0
    for _ in range(nf):
        n = int(tok[p])
        tris += n - 2
        p += n + 1
    return tris


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def counts(directory):
    with open(os.path.join(directory, "decomposition.json")) as f:
        d = json.load(f)
    kind_of_instance = {i["id"]: i["kind"] for i in d["instances"]}
    classes = {k: 0 for k in KINDS}
    for c in d["classes"]:
        kinds = {kind_of_instance[i] for i in c["instances"]}
        check(len(kinds) == 1, "%s: class %d mixes kinds %s" % (directory, c["id"], kinds))
        classes[kinds.pop()] += 1
    instances = {k: 0 for k in KINDS}
    for i in d["instances"]:
        instances[i["kind"]] += 1
    return d, classes, instances


def corner_classes(out, scene, n):
    """Discrete classes of the scene with exactly n instances, each an r x r x 3 corner of area 3/16."""
    d, _, _ = counts(os.path.join(out, scene))
    inst = {i["id"]: i for i in d["instances"]}
    return len([c for c in d["classes"] if c["kind"] == "discrete" and len(c["instances"]) == n
                and all(abs(inst[i]["area"] - 3.0 / 16) < 1e-9 for i in c["instances"])])


def main(argv):
    cli, out = argv[1], argv[2]
    readme = os.path.join(out, "README.md")
    t0 = time.time()
    rc = subprocess.call(["bash", os.path.join(ROOT, "paper_figures", "make_figures.sh"), "--small",
                          "--out", out, "--readme", readme, cli])
    print("make_figures.sh --small: exit %d, %.1f s" % (rc, time.time() - t0))
    check(rc == 0, "make_figures.sh exit code %d" % rc)
    if rc != 0:
        return 1
    text = open(readme).read()

    # images
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    scenes = ["exemplar", "box_2x3x5", "l_prism"]
    check(len(links) == len(scenes), "README has %d images, want %d" % (len(links), len(scenes)))
    for link in links:
        check(os.path.isfile(os.path.join(out, link)), "README image %s missing" % link)
    for s in scenes:
        png = os.path.join(out, s + ".png")
        check(os.path.isfile(png), "%s missing" % png)
        if os.path.isfile(png):
            check(png_size(png) == (960, 480), "%s: PNG size %s, want (960, 480)" % (png, png_size(png)))

    # table rows
    rows = {}
    lines = text.split("\n")
    start = [i for i, l in enumerate(lines) if l.startswith("| figure | scene |")]
    check(len(start) == 1, "one table header")
    if start:
        for l in lines[start[0] + 2:]:
            if not l.startswith("|"):
                break
            cells = [c.strip() for c in l.strip("|").split("|")]
            rows[cells[1]] = cells
    check(sorted(rows) == sorted(scenes), "table scenes %s" % sorted(rows))
    row_re = re.compile(r"^(\d+) \((\d+) / (\d+) / (\d+)\)$")
    parsed = {}
    for s, cells in rows.items():
        fig, scene, method, tris, r, cls, inst, motions, seconds, paper = cells
        d, c, i = counts(os.path.join(out, s))
        check(method == "exact", "%s: method %s" % (s, method))
        check(int(tris) == off_triangles(os.path.join(ROOT, "data", s + ".off")), "%s: triangles %s" % (s, tris))
        check(r == "0.25" and d["r"] == "0.25", "%s: r %s / %s" % (s, r, d["r"]))
        m1, m2 = row_re.match(cls), row_re.match(inst)
        check(bool(m1 and m2), "%s: cannot parse %r %r" % (s, cls, inst))
        if not (m1 and m2):
            continue
        pc = tuple(int(x) for x in m1.groups())
        pi = tuple(int(x) for x in m2.groups())
        parsed[s] = (pc, pi)
        check(pc == (len(d["classes"]),) + tuple(c[k] for k in KINDS), "%s: classes %s vs json %s" % (s, pc, c))
        check(pi == (len(d["instances"]),) + tuple(i[k] for k in KINDS), "%s: instances %s vs json %s" % (s, pi, i))
        check(int(motions) == d["stats"].get("fo_motions", len(d["transforms"])), "%s: motions %s" % (s, motions))
        check(abs(float(seconds) - d["stats"]["seconds"]["total"]) <= 0.05 + 1e-9, "%s: seconds %s" % (s, seconds))
        check(paper == "", "%s: the paper reports no time for it: %r" % (s, paper))  # exemplar, box, L prism

    # hand-derived counts (see the docstring)
    check(parsed.get("box_2x3x5") == ((3, 1, 1, 1), (26, 6, 12, 8)), "box_2x3x5 hand counts: %s" % (parsed.get("box_2x3x5"),))
    ex = parsed.get("exemplar")
    check(ex is not None and ex[0][1:3] == (1, 1) and ex[1][1:3] == (10, 24), "exemplar planar/extrusion: %s" % (ex,))
    check(corner_classes(out, "exemplar", 12) == 1, "exemplar: %d discrete classes of 12 corners of area 3/16, want 1"
          % corner_classes(out, "exemplar", 12))
    lp = parsed.get("l_prism")
    check(lp is not None and lp[0][1:3] == (1, 1) and lp[1][1:3] == (8, 18), "l_prism planar/extrusion: %s" % (lp,))
    check(corner_classes(out, "l_prism", 10) == 1, "l_prism: %d discrete classes of 10 corners of area 3/16, want 1"
          % corner_classes(out, "l_prism", 10))

    print("%d failure(s)" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
