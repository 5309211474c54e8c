# Decompositions through Python: classes, kinds and areas derived by hand, the same JSON as the CLI,
# independence of the thread count, the four conventions, numpy meshes in and out.
import json
import warnings
from fractions import Fraction

import numpy as np
import pytest

import microtiles
from conftest import BOX, CUBE

R = Fraction(1, 4)


def kinds_counts_areas(d):
    """{class id: (kind, number of instances, total area)}"""
    area = {c.id: 0.0 for c in d.classes}
    for i in d.instances:
        area[i.cls] += i.area
    return {c.id: (c.kind, len(c.instances), area[c.id]) for c in d.classes}


def without_seconds(text):
    j = json.loads(text)
    del j["stats"]["seconds"]
    return j


def test_box_classes_and_areas(box):
    # Box [0,2]x[0,3]x[0,5], r = 1/4 (examples/CMakeLists.txt derives the same numbers):
    #   discrete: 8 corners, each the three r x r squares where the r-ball meets both edges of a
    #     face: 3r^2 = 3/16 each, 1.5 in all;
    #   extrusion: 12 edges, a strip of width r on both faces minus the corner squares, 2r(L - 2r):
    #     17 in all (edge lengths 4 * (2 + 3 + 5) = 40: 2r * 40 - 12 * 4r^2 = 20 - 3);
    #   planar: the 6 faces shrunk by r: 2(1.5 * 2.5 + 1.5 * 4.5 + 2.5 * 4.5) = 43.5.
    assert kinds_counts_areas(box) == {0: ("discrete", 8, pytest.approx(1.5, abs=1e-12)),
                                       1: ("planar", 6, pytest.approx(43.5, abs=1e-12)),
                                       2: ("extrusion", 12, pytest.approx(17, abs=1e-12))}
    assert box.r2 == R * R and isinstance(box.r2, Fraction)
    assert box.complete
    # 116 motions: the identity, then the proper signed permutations mapping a corner's octant
    # onto another's (examples/CMakeLists.txt counts them).
    assert len(box.motions) == 116
    assert box.stats["tiles"] == 26 and box.stats["classes"] == 3 and box.stats["triangles"] == 12


def test_cube_corners_edges_faces(cube):
    # [1/2, 2]^3, side 3/2, r = 1/4: corners 3r^2 = 3/16; edges 2r(3/2 - 2r) = 1/2; faces
    # (3/2 - 2r)^2 = 1. A corner's F_o: the motions carrying its octant onto one of the 8 corners'
    # octants, 3 rotations each about the diagonal: 24 (the rotation group of the cube).
    by_kind = {}
    for i in cube.instances:
        by_kind.setdefault(i.kind, []).append(i)
    assert {k: len(v) for k, v in by_kind.items()} == {"discrete": 8, "extrusion": 12, "planar": 6}
    for kind, area in (("discrete", 3 / 16), ("extrusion", 1 / 2), ("planar", 1)):
        for i in by_kind[kind]:
            assert i.area == pytest.approx(area, abs=1e-12)
    assert all(len(i.motions) == 24 for i in by_kind["discrete"])
    assert all(i.motions == [] for i in by_kind["planar"] + by_kind["extrusion"])
    # Extrusion directions are exact primitive integer vectors along the axes.
    dirs = {i.direction for i in by_kind["extrusion"]}
    assert dirs == {(1, 0, 0), (0, 1, 0), (0, 0, 1)}
    assert all(isinstance(x, Fraction) for d in dirs for x in d)
    assert all(i.direction is None for i in by_kind["discrete"])


def test_same_json_as_the_cli(cube, cli_decomposition):
    cli_json, _ = cli_decomposition(CUBE)
    del cli_json["stats"]["seconds"]
    assert without_seconds(cube.to_json()) == cli_json


def test_compact_form_and_fo_lists(cube, cli_decomposition, scratch):
    # The cube's 8 corners: representative τ_0 = the class's first instance, G = the identity and
    # the two turns about τ_0's diagonal (|F_o| = 24 = 8 corners x 3), one canonical motion per
    # corner, the identity for τ_0; F_o(τ_i) = ⋃_j C_j G C_i⁻¹ (checked here by value).
    corners = next(c for c in cube.classes if c.kind == "discrete")
    assert corners.representative == corners.instances[0]
    assert len(corners.stabilizer) == 3 and corners.stabilizer[0] == 0
    rho = cube.instances[corners.representative]
    assert rho.canonical == 0
    C = {i: cube.motions[cube.instances[i].canonical] for i in corners.instances}
    for i in corners.instances:
        Ci_inverse = C[i].inverse()
        expanded = {C[j] * cube.motions[g] * Ci_inverse for j in corners.instances for g in corners.stabilizer}
        assert expanded == {cube.motions[m] for m in cube.instances[i].motions}
    # write(fo_lists=True) is the CLI's --fo-lists; both read back to the same lists.
    cli_json, _ = cli_decomposition(CUBE, "--fo-lists")
    cube.write(scratch / "py-lists", fo_lists=True)
    written = json.loads((scratch / "py-lists" / "decomposition.json").read_text())
    del cli_json["stats"]["seconds"], written["stats"]["seconds"]
    assert written == cli_json
    assert all("transforms" in i for i in written["instances"] if i["kind"] == "discrete")
    back = microtiles.read_decomposition(scratch / "py-lists")
    assert [i.motions for i in back.instances] == [i.motions for i in cube.instances]


def test_compact_form_only(cube, scratch):
    # fo_lists=False: the cube's 8 corners keep G (3 motions) and a canonical motion each, no lists;
    # the named motions are the identity, the two turns of G and the 7 other corners' canonical
    # motions at most (10 < 24 of the lists); the same JSON; queries ask for expand_fo_lists().
    lean = microtiles.decompose(CUBE, r="1/4", fo_lists=False)
    assert not lean.fo_lists and cube.fo_lists
    assert all(i.motions == [] for i in lean.instances)
    assert len(lean.motions) <= 10 < len(cube.motions)
    assert without_seconds(lean.to_json()) == without_seconds(cube.to_json())
    with pytest.raises(ValueError, match="expand_fo_lists"):
        lean.class_motions(0)
    with pytest.raises(ValueError, match="expand_fo_lists"):
        lean.write(scratch / "lean-lists", fo_lists=True)
    lean.expand_fo_lists()
    assert lean.fo_lists
    assert [i.motions for i in lean.instances] == [i.motions for i in cube.instances]
    assert lean.motions == cube.motions


def test_threads_do_not_change_the_result(box):
    two = microtiles.decompose(BOX, r="1/4", threads=2)
    every = microtiles.decompose(BOX, r="1/4", threads=0)
    assert without_seconds(two.to_json()) == without_seconds(box.to_json())
    assert without_seconds(every.to_json()) == without_seconds(box.to_json())


@pytest.mark.parametrize("oriented,reflections,corner_fo", [
    (False, False, 24), (True, False, 24),
    # A reflection of the cube maps the solid onto itself, so outward sides too: all 48 symmetries.
    (False, True, 48), (True, True, 48)])
def test_conventions(oriented, reflections, corner_fo):
    d = microtiles.decompose(CUBE, r="1/4", oriented=oriented, reflections=reflections, threads=1)
    assert (d.oriented, d.reflections) == (oriented, reflections)
    assert d.motions[0].is_identity
    # The identity is in every discrete F_o, and every motion of an F_o maps the instance onto one.
    for i in d.instances:
        if i.kind == "discrete":
            assert 0 in i.motions
            assert i.images[i.motions.index(0)] == i.id
            assert len(i.motions) == corner_fo
            assert all(0 <= j < len(d.instances) for j in i.images)
    # The classes partition the instances, and an instance's class lists it.
    listed = sorted(j for c in d.classes for j in c.instances)
    assert listed == list(range(len(d.instances)))
    for c in d.classes:
        assert all(d.instances[j].cls == c.id and d.instances[j].kind == c.kind for j in c.instances)
    # Improper motions appear exactly when admitted.
    assert any(not m.is_proper for m in d.motions) == reflections


def test_numpy_mesh_in(cube):
    # The cube [1/2, 2]^3 of cube_quads.off as numpy arrays: halves as Fractions in an object
    # array, triangles as int64.
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)])
    V = np.array([[Fraction(1, 2) + Fraction(3, 2) * c for c in row] for row in corners], dtype=object)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    F = np.array([t for a, b, c, e in quads for t in ((a, b, c), (a, c, e))], dtype=np.int64)
    s = microtiles.Scene.from_arrays(V, F)
    assert s.vertex_count == 8 and s.triangle_count == 12
    assert s.vertices[7] == (2, 2, 2) and s.vertices[0] == (Fraction(1, 2),) * 3
    d = microtiles.decompose(s, r=Fraction(1, 4), threads=1)
    assert kinds_counts_areas(d) == kinds_counts_areas(cube)
    # Integer coordinates and floats that are the numbers they print as (no warning) give the
    # same exact scene.
    s_int = microtiles.Scene.from_arrays(corners * 3, F)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s_float = microtiles.Scene.from_arrays(corners * 3.0, F)
    assert s_int.vertices == s_float.vertices
    assert s_int.V.dtype == np.float64 and s_int.V.shape == (8, 3) and s_int.F.dtype == np.int32


def test_tile_mesh_is_tiles_ply(cube, cli_decomposition):
    _, out = cli_decomposition(CUBE)
    lines = (out / "tiles.ply").read_text().splitlines()
    nv = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
    start = lines.index("end_header") + 1
    V = np.array([[float(x) for x in l.split()] for l in lines[start:start + nv]])
    faces = np.array([[int(x) for x in l.split()] for l in lines[start + nv:]])
    assert cube.V.dtype == np.float64 and cube.F.dtype == np.int32
    assert cube.V.shape == V.shape and np.array_equal(cube.V, V)  # the same doubles, not close ones
    assert np.array_equal(cube.F, faces[:, 1:4])
    assert np.array_equal(cube.face_instance, faces[:, 4]) and np.array_equal(cube.face_class, faces[:, 5])
    assert np.array_equal(cube.face_rgb, faces[:, 6:9])
    # The triangles cover each instance's area.
    a, b, c = (cube.V[cube.F[:, k]] for k in range(3))
    tri_area = np.linalg.norm(np.cross(b - a, c - a), axis=1) / 2
    for i in cube.instances:
        assert tri_area[cube.face_instance == i.id].sum() == pytest.approx(i.area, rel=1e-9)
