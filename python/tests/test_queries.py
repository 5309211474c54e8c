# Using the tiles from Python: partial symmetries, permutation groups, assembly rules, similarity,
# decompositions read back, pictures; cross-checked with the CLI where it prints the same thing.
import json
import math
import struct

import numpy as np
import pytest

import microtiles
from conftest import BOX, CUBE, L_PRISM


def corners(d):
    return [i.id for i in d.instances if i.kind == "discrete"]


def test_partial_symmetries(box, cli, cli_decomposition):
    ids = corners(box)
    q = box.partial_symmetries(ids)
    # A motion mapping every corner onto a corner is a symmetry of the box: the identity and the
    # three half-turns about the axes through the centre (1, 3/2, 5/2).
    assert q.instances == ids and len(q.motions) == 4 and q.motions[0] == 0
    assert q.images[0] == ids
    assert {(box.motions[m].rotation[0][0], box.motions[m].rotation[1][1], box.motions[m].rotation[2][2])
            for m in q.motions[1:]} == {(1, -1, -1), (-1, 1, -1), (-1, -1, 1)}
    _, out = cli_decomposition(BOX)
    rc, text, _ = cli("query", out, "--instances", ",".join(map(str, ids)), "--json")
    assert rc == 0 and [m["id"] for m in json.loads(text)["motions"]] == q.motions
    # One corner: its whole F_o, 24 motions.
    assert len(box.partial_symmetries([ids[0]]).motions) == 24
    planar = next(i.id for i in box.instances if i.kind == "planar")
    with pytest.raises(ValueError) as e:
        box.partial_symmetries([planar])
    rc, _, err = cli("query", out, "--instances", str(planar))
    assert rc == 2 and err == "error: " + str(e.value) + "\n"


def test_class_motions_and_groups(box):
    corner_class = box.instances[corners(box)[0]].cls
    # Every motion the decomposition lists is in some corner's F_o (the only discrete class).
    assert box.class_motions(corner_class) == list(range(len(box.motions)))
    planar_class = next(c.id for c in box.classes if c.kind == "planar")
    assert box.class_motions(planar_class) == []
    (g,) = box.groups()
    # G_tau of a corner: the rotations by 0, 120 and 240 degrees about its diagonal; the group of
    # the class is G_tau wr S_8 of order 3^8 * 8!.
    assert (g.cls, g.n, len(g.self_motions), g.consistent) == (corner_class, 8, 3, True)
    assert g.order == 3 ** 8 * math.factorial(8)


def test_rules(box, cli_decomposition):
    rules = box.rules()
    kinds = {c.id: c.kind for c in box.classes}
    # On each face a corner's r x r square borders the two edge strips and meets the shrunk face
    # (planar) only in its inner vertex; edges border faces; no class borders itself (two edge
    # strips of a face touch in a point only). Classes: 0 discrete, 1 planar, 2 extrusion.
    assert {(r.class_a, r.class_b) for r in rules.rules} == {(0, 2), (1, 2)}
    assert all((r.kind_a, r.kind_b) == (kinds[r.class_a], kinds[r.class_b]) for r in rules.rules)
    assert rules.unmatched == 0 and rules.same_class_discrete == 0
    assert {s.cls: (s.bordering_classes, s.borders_itself) for s in rules.slippable} == {
        1: ([2], False), 2: ([0, 1], False)}
    assert sum(len(r.occurrences) for r in rules.rules) == len(box.adjacency)
    _, out = cli_decomposition(BOX)
    mine = json.loads(box.rules_json(str(out)))
    from_cli = json.loads(microtiles.read_decomposition(out).rules_json(str(out)))
    assert mine == from_cli


def test_read_back(box, cli_decomposition):
    _, out = cli_decomposition(BOX)
    back = microtiles.read_decomposition(out)
    assert [(c.id, c.kind, c.instances) for c in back.classes] == [(c.id, c.kind, c.instances) for c in box.classes]
    assert [m.rotation for m in back.motions] == [m.rotation for m in box.motions]
    assert [i.motions for i in back.instances] == [i.motions for i in box.instances]
    assert back.V.shape == (0, 3)  # decomposition.json has no tile geometry
    with pytest.raises(ValueError, match="no tile geometry"):
        back.render()


def test_similar(cli, scratch):
    # A = the box, B = the L prism at r = 1/4. The L prism has reflex corners the box lacks, so
    # B is not r-similar to A; every neighbourhood of the box (convex corners, 90-degree edges,
    # faces) occurs on the L prism, so A is r-similar to B.
    s = microtiles.similar(BOX, L_PRISM, r="1/4", threads=1)
    assert (s.b_in_a, s.a_in_b) == (False, True)
    assert s.missing_in_b == [] and s.missing_in_a
    assert all(m.kind == "discrete" for m in s.missing_in_a)
    assert all(s.side[i] == 1 for m in s.missing_in_a for i in m.instances)
    assert s.gap > 2 * (1 / 4) and s.offset[0] > 0
    assert len(s.side) == len(s.joint.instances)
    rc, text, err = cli("similar", BOX, L_PRISM, "--r", "1/4", "--threads", "1", "--json", "--no-png",
                        "-o", scratch / "similar")
    assert rc == 0, err
    assert json.loads(s.to_json(str(BOX), str(L_PRISM))) == json.loads(text)
    # The cube and the box have the same neighbourhoods at r = 1/4: similar both ways.
    t = microtiles.similar(CUBE, BOX, r="1/4", threads=1)
    assert (t.b_in_a, t.a_in_b) == (True, True)


def png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def test_render(box, cli, cli_decomposition, scratch):
    im = box.render(view="iso,top", size=(400, 300))
    assert im.shape == (300, 400, 3) and im.dtype == np.uint8
    colours = {tuple(p) for p in im.reshape(-1, 3)}
    assert (255, 255, 255) in colours and len(colours) > 20  # background and shaded tiles
    png = scratch / "box.png"
    box.render_png(png, view="iso,top", size=(400, 300))
    assert png_size(png) == (400, 300)
    # The same picture as `microtiles render` of the CLI's folder.
    _, out = cli_decomposition(BOX)
    rc, _, err = cli("render", out, "--views", "iso,top", "--size", "400x300", "-o", scratch / "cli.png")
    assert rc == 0, err
    assert png.read_bytes() == (scratch / "cli.png").read_bytes()
    microtiles.render_png(out, scratch / "folder.png", view="iso,top", size="400x300")
    assert (scratch / "folder.png").read_bytes() == png.read_bytes()
    with pytest.raises(ValueError, match="highlight 7: no such class"):
        box.render(highlight=7)
    with pytest.raises(ValueError) as e:
        box.render(view="sideways")
    rc, _, err = cli("render", out, "--view", "sideways", "-o", scratch / "x.png")
    assert rc == 2 and err == "error: " + str(e.value) + "\n"
