"""Exact microtile decompositions (Kalojanov et al. 2012, "Microtiles: Extracting Building Blocks
from Correspondences") from Python.

    import microtiles
    d = microtiles.decompose(microtiles.Scene.load("data/box_2x3x5.off"), r="1/4")
    for c in d.classes:
        print(c.id, c.kind, len(c.instances))

Exact numbers (coordinates, r, motions) are fractions.Fraction; display geometry (d.V, d.F, the
motions' R and t) is numpy float64. Every geometric decision is made exactly by the C++ library;
floats only ever come out, for display. Bad input raises ValueError, a target that cannot be
written OSError, both with the one-line message the microtiles CLI prints. Ctrl-C stops a
running decomposition (KeyboardInterrupt).
"""
import decimal
import json
import math
import numbers
import warnings
from fractions import Fraction

from . import _microtiles
from ._microtiles import (AssemblyRule, AssemblyRules, Adjacency, ClassGroup, Decomposition, Instance,
                          MicrotilesWarning, MissingClass, Motion, QueryResult, Scene, Similarity,
                          SlippableBorders, TileClass, read_decomposition, render_png)

__all__ = ["set_progress", "Scene", "Decomposition", "Motion", "Instance", "TileClass", "Adjacency", "QueryResult",
           "ClassGroup", "AssemblyRule", "AssemblyRules", "SlippableBorders", "Similarity", "MissingClass",
           "MicrotilesWarning", "FloatInputWarning", "decompose", "similar", "read_decomposition",
           "render_png", "rational", "exact_text"]


class FloatInputWarning(MicrotilesWarning):
    """A binary float was given where an exact number is meant; it was taken at its exact value."""


class _Floats:
    """Collects the floats of one call whose exact value is not the decimal that Python prints."""

    def __init__(self):
        self.count = 0
        self.example = None

    def note(self, value):
        if Fraction(value) != Fraction(repr(value)):
            self.count += 1
            if self.example is None:
                self.example = value

    def warn(self, what, stacklevel=3):
        if self.count:
            v = self.example
            warnings.warn(
                f"{what}: {self.count} binary float(s) taken at their exact value ({v!r} is {Fraction(v)}); "
                "binary floats rarely mean what was typed: pass int, str ('0.1', '1/3') or Fraction",
                FloatInputWarning, stacklevel=stacklevel)


def _text(x, what, floats):
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        raise TypeError(f"{what}: expected a number, got a bool")
    if isinstance(x, numbers.Integral):
        return str(int(x))
    if isinstance(x, numbers.Rational):
        return f"{x.numerator}/{x.denominator}"
    if isinstance(x, decimal.Decimal):
        if not x.is_finite():
            raise ValueError(f"{what}: non-finite value ({x})")
        f = Fraction(x)
        return f"{f.numerator}/{f.denominator}"
    if isinstance(x, numbers.Real):  # float, numpy.float64, numpy.float32 (exact in a double)
        v = float(x)
        if not math.isfinite(v):
            raise ValueError(f"{what}: non-finite value ({v})")
        floats.note(v)
        f = Fraction(v)  # a double is a dyadic rational: exact
        return f"{f.numerator}/{f.denominator}"
    raise TypeError(f"{what}: expected int, str, Fraction, Decimal or float, got {type(x).__name__}")


def exact_text(x, what="number"):
    """The exact "p/q" (or decimal) text of a number as microtiles reads it; floats warn."""
    floats = _Floats()
    t = _text(x, what, floats)
    floats.warn(what)
    return t


def rational(x):
    """x as the exact Fraction microtiles computes with ("0.1" is 1/10; the float 0.1 is not)."""
    floats = _Floats()
    t = _text(x, "number", floats)
    floats.warn("number")
    return _microtiles._exact(t)


def _rows(a, what, width=3):
    rows = a.tolist() if hasattr(a, "tolist") else list(a)
    out = []
    for i, row in enumerate(rows):
        row = list(row) if not isinstance(row, str) else [row]
        if len(row) != width:
            raise ValueError(f"{what}: row {i} has {len(row)} entries, expected {width}")
        out.append(row)
    return out


def _from_arrays(vertices, faces):
    """A scene from vertex coordinates (n x 3: int, str, Fraction, Decimal or float; a numpy array
    too) and triangles (m x 3 vertex indices), cleaned as Scene.load cleans a file."""
    floats = _Floats()
    vs = [tuple(_text(x, f"vertex {i}", floats) for x in row) for i, row in enumerate(_rows(vertices, "vertices"))]
    fs = []
    for i, row in enumerate(_rows(faces, "faces")):
        for v in row:
            if isinstance(v, bool) or not isinstance(v, numbers.Integral):
                raise ValueError(f"faces: row {i}: vertex index {v!r} is not an integer")
        fs.append(tuple(int(v) for v in row))
    floats.warn("Scene.from_arrays")
    return Scene._from_exact(vs, fs)


Scene.from_arrays = staticmethod(_from_arrays)


def _radius(r, r_rel):
    if r is not None and r_rel is not None:
        raise ValueError("give r or r_rel, not both")
    floats = _Floats()
    r_text = _text(r, "r", floats) if r is not None else ""
    rel_text = _text(r_rel, "r_rel", floats) if r_rel is not None else ("" if r is not None else "0.016")
    floats.warn("r" if r is not None else "r_rel", stacklevel=4)
    return r_text, rel_text


def _scene(s):
    return s if isinstance(s, Scene) else Scene.load(s)


def set_progress(progress):
    """Progress of the long calls (decompose, similar, Scene.load, render...), stage by stage.

    progress: True for one updating line per stage on sys.stderr (as the CLI draws on a terminal),
    a callable progress(stage, done, total, finished) (total 0: the stage does not count its
    work; called at most ten times a second from the calling thread, with the GIL; an exception
    it raises stops the call and is raised from it), or None / False for none (the default).
    """
    if progress is True:
        progress = _print_progress
    elif progress is False:
        progress = None
    elif progress is not None and not callable(progress):
        raise TypeError("set_progress: expected True, False, None or a callable")
    _microtiles._set_progress(progress)


def _print_progress(stage, done, total, finished):
    import sys
    count = f" {done}/{total}" if total > 0 else ""
    sys.stderr.write(f"\r\x1b[K[microtiles] {stage}{count}" + ("\n" if finished else ""))
    sys.stderr.flush()


def decompose(scene, r=None, r_rel=None, oriented=False, reflections=False, threads=0, fo_lists=True):
    """The exact microtile decomposition of `scene` (a Scene or a mesh path).

    r: the radius (exact: "1/4", "0.25", Fraction(1, 4), 1); or r_rel: relative to the bounding-box
    diagonal (default "0.016", as the CLI). oriented: neighbourhoods carry the outward side;
    reflections: admit improper motions. threads: worker threads, 0 = every core (the result does
    not depend on it). fo_lists=False keeps F_o in compact form only (linear in repetition; the
    queries then need expand_fo_lists() first). The GIL is released while it runs; Ctrl-C raises
    KeyboardInterrupt.
    """
    r_text, rel_text = _radius(r, r_rel)
    return _microtiles._decompose(_scene(scene), r_text, rel_text, bool(oriented), bool(reflections), int(threads),
                                  bool(fo_lists))


def similar(a, b, r=None, r_rel=None, oriented=False, reflections=False, threads=0):
    """r-similarity of two shapes both ways (paper Sec. 4-5): a Similarity with b_in_a (B ≼ A),
    a_in_b, the classes each side lacks, and the joint Decomposition. r_rel is relative to A's
    diagonal."""
    r_text, rel_text = _radius(r, r_rel)
    return _microtiles._similar(_scene(a), _scene(b), r_text, rel_text, bool(oriented), bool(reflections),
                                int(threads))


Decomposition.stats = property(lambda self: json.loads(self.to_json())["stats"],
                               doc='the "stats" object of decomposition.json (counts, seconds per stage)')
