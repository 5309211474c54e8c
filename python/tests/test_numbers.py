# Exact numbers across the boundary: Fractions in and out, floats taken at their exact value with
# a warning, the motions exact and as floats.
import warnings
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

import microtiles
from conftest import BOX


@pytest.mark.parametrize("given,exact", [
    ("0.1", Fraction(1, 10)), ("-0.25", Fraction(-1, 4)), ("3/4", Fraction(3, 4)), ("1e-3", Fraction(1, 1000)),
    ("+.5E2", Fraction(50)), (7, Fraction(7)), (np.int64(-3), Fraction(-3)), (Fraction(1, 3), Fraction(1, 3)),
    (Decimal("0.1"), Fraction(1, 10)), ("123456789012345678901234567890/7", Fraction(123456789012345678901234567890, 7)),
    (0.5, Fraction(1, 2))])
def test_round_trip(given, exact):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none of these is an inexact float
        q = microtiles.rational(given)
    assert type(q) is Fraction and q == exact


def test_float_taken_exactly_with_a_warning():
    with pytest.warns(microtiles.FloatInputWarning, match=r"0\.1 is 3602879701896397/36028797018963968"):
        q = microtiles.rational(0.1)
    assert q == Fraction(0.1) and q != Fraction(1, 10)
    with pytest.warns(microtiles.FloatInputWarning, match=r"Scene.from_arrays: 3 binary float"):
        s = microtiles.Scene.from_arrays(np.array([[0.1, 0, 0], [1, 0.2, 0], [0, 1, 0.3]]), [[0, 1, 2]])
    assert s.vertices[0] == (Fraction(0.1), 0, 0) and s.vertices[2][2] == Fraction(0.3)


def test_scene_vertices_round_trip():
    pts = [(Fraction(1, 3), Fraction(-2, 7), 0), ("1/3", "0.5", "2"), (0, 1, Fraction(10**30 + 1, 3))]
    s = microtiles.Scene.from_arrays(pts, [(0, 1, 2)])
    assert s.vertices == [(Fraction(1, 3), Fraction(-2, 7), 0), (Fraction(1, 3), Fraction(1, 2), 2),
                          (0, 1, Fraction(10**30 + 1, 3))]
    assert s.V[0, 0] == float(Fraction(1, 3))


def test_r_as_fraction_int_or_text_gives_one_r2():
    box = BOX
    by_text = microtiles.decompose(box, r="0.25", threads=1)
    by_fraction = microtiles.decompose(box, r=Fraction(1, 4), threads=1)
    assert by_text.r2 == by_fraction.r2 == Fraction(1, 16)
    assert by_text.r == "0.25" and by_fraction.r == "1/4"  # r as given, as the JSON records it
    # r_rel is relative to the bounding-box diagonal: sqrt(4 + 9 + 25) = sqrt(38); r_rel = 1/8 gives
    # r^2 = 38/64.
    rel = microtiles.decompose(box, r_rel="1/8", threads=1)
    assert rel.r2 == Fraction(38, 64) and rel.r == "rel:1/8"
    assert microtiles.Scene.load(box).diag2 == 38


def test_motions_exact_and_float(box):
    for m in box.motions:
        rot = m.rotation
        assert all(type(x) is Fraction for row in rot for x in row)
        assert all(type(x) is Fraction for x in m.translation)
        # Box motions are signed permutations with integer translations.
        assert sorted(abs(x) for row in rot for x in row) == [0] * 6 + [1] * 3
        assert m.R.dtype == np.float64 and np.array_equal(m.R, np.array(rot, dtype=float))
        assert np.array_equal(m.t, np.array(m.translation, dtype=float))
        assert m.det == 1 and m.is_proper
        assert (m * m.inverse()).is_identity
    # The half-turn about the z axis through the centre, (x, y, z) -> (2 - x, 3 - y, z), maps all
    # 8 corners (examples/CMakeLists.txt).
    half_turn = [m for m in box.motions if m.rotation == [(-1, 0, 0), (0, -1, 0), (0, 0, 1)]
                 and m.translation == (2, 3, 0)]
    assert len(half_turn) == 1
    assert repr(half_turn[0]) == "R = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]], t = [2, 3, 0]"
    assert half_turn[0] * half_turn[0] == box.motions[0]
