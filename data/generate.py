#!/usr/bin/env python3
"""Generate the bundled microtiles scenes as exact-decimal OFF files.

Python 3 standard library only.  Usage:  python3 data/generate.py [OUTDIR]
(default OUTDIR: the directory of this script).

Every coordinate is an integer or a fractions.Fraction whose denominator has
only the prime factors 2 and 5, and is printed as an exact short decimal
(never through float).  Every mesh is a closed, consistently outward-oriented
(CCW seen from outside) 2-manifold triangle mesh.  Axis-aligned solids are built
as unions of cells of a rectilinear grid: a boundary quad (two triangles) is
emitted for every cell face between a filled and an empty cell, so all vertices
lie on grid lines and there are no T-junctions.

Self-checks (the script fails loudly if any does not hold):
  * every undirected edge has exactly two incident triangles, traversed in
    opposite directions (closed, consistently oriented, edge-manifold);
  * every vertex is manifold (the triangles around it form a single fan);
  * no zero-area triangle, no duplicate triangle, no unused vertex;
  * the volume by the divergence theorem is positive and equals the expected
    volume (voxel cells: sum of the filled cells' volumes).
"""

import os
import sys
from fractions import Fraction

F = Fraction


# ---------------------------------------------------------------------------
# exact decimal formatting

def fmt(q):
    """Exact decimal representation of a rational with denominator 2^a 5^b."""
    q = F(q)
    if q.denominator == 1:
        return str(q.numerator)
    d = q.denominator
    for f in (2, 5):
        while d % f == 0:
            d //= f
    if d != 1:
        raise ValueError("coordinate %s has no finite decimal expansion" % q)
    # smallest k with q * 10^k integral
    k = 0
    while (q * 10 ** k).denominator != 1:
        k += 1
    n = q * 10 ** k
    assert n.denominator == 1
    n = n.numerator
    sign = "-" if n < 0 else ""
    s = str(abs(n)).rjust(k + 1, "0")
    out = sign + s[:-k] + "." + s[-k:]
    assert F(out) == q, (out, q)
    return out


# ---------------------------------------------------------------------------
# mesh container

class Mesh:
    def __init__(self, name):
        self.name = name
        self.verts = []          # list of tuples of Fractions
        self.index = {}          # vertex -> index (exact merge)
        self.tris = []           # list of (a, b, c)

    def v(self, p):
        p = tuple(F(c) for c in p)
        i = self.index.get(p)
        if i is None:
            i = len(self.verts)
            self.verts.append(p)
            self.index[p] = i
        return i

    def tri(self, a, b, c):
        self.tris.append((self.v(a), self.v(b), self.v(c)))

    def quad(self, a, b, c, d):
        """Quad a,b,c,d in CCW order (seen from outside) -> two triangles."""
        self.tri(a, b, c)
        self.tri(a, c, d)

    def add(self, other):
        for t in other.tris:
            self.tri(*(other.verts[i] for i in t))

    def bbox(self):
        lo = tuple(min(p[k] for p in self.verts) for k in range(3))
        hi = tuple(max(p[k] for p in self.verts) for k in range(3))
        return lo, hi

    def write_off(self, path):
        with open(path, "w", newline="\n") as f:
            f.write("OFF\n")
            f.write("%d %d 0\n" % (len(self.verts), len(self.tris)))
            for p in self.verts:
                f.write(" ".join(fmt(c) for c in p) + "\n")
            for t in self.tris:
                f.write("3 %d %d %d\n" % t)


# ---------------------------------------------------------------------------
# checks

def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def pt(p):
    return "(" + ", ".join(fmt(c) for c in p) + ")"


class CheckError(Exception):
    pass


def check(mesh, expected_volume):
    name = mesh.name
    V, T = mesh.verts, mesh.tris
    if not T:
        raise CheckError("%s: no triangles" % name)

    # degenerate / duplicate triangles
    seen = set()
    for t in T:
        a, b, c = t
        if len({a, b, c}) != 3:
            raise CheckError("%s: triangle %s repeats a vertex" % (name, t))
        n = cross(sub(V[b], V[a]), sub(V[c], V[a]))
        if n == (0, 0, 0):
            raise CheckError("%s: zero-area triangle %s" % (name, t))
        key = tuple(sorted(t))
        if key in seen:
            raise CheckError("%s: duplicate triangle %s" % (name, t))
        seen.add(key)

    # unused vertices
    used = set(i for t in T for i in t)
    if len(used) != len(V):
        raise CheckError("%s: %d unused vertices" % (name, len(V) - len(used)))

    # edges: exactly two incident triangles, opposite directions
    directed = {}
    for fi, (a, b, c) in enumerate(T):
        for e in ((a, b), (b, c), (c, a)):
            if e in directed:
                raise CheckError("%s: directed edge %s -> %s used twice (orientation "
                                 "inconsistent or non-manifold edge)"
                                 % (name, pt(V[e[0]]), pt(V[e[1]])))
            directed[e] = fi
    undirected = {}
    for (a, b) in directed:
        undirected.setdefault((min(a, b), max(a, b)), []).append((a, b))
    for e, lst in undirected.items():
        if len(lst) != 2:
            raise CheckError("%s: edge %s - %s has %d incident triangles"
                             % (name, pt(V[e[0]]), pt(V[e[1]]), len(lst)))
        (a, b), (c, d) = lst
        if not (a == d and b == c):
            raise CheckError("%s: edge %s not traversed in opposite directions"
                             % (name, e))

    # manifold vertices: the triangles around each vertex form one fan (cycle)
    around = {}
    for (a, b, c) in T:
        around.setdefault(a, []).append((b, c))
        around.setdefault(b, []).append((c, a))
        around.setdefault(c, []).append((a, b))
    for vtx, links in around.items():
        nxt = {}
        for (p, q) in links:
            nxt[p] = q          # edges are unique, so p is unique
        start = links[0][0]
        p, steps = start, 0
        while True:
            p = nxt[p]
            steps += 1
            if p == start:
                break
        if steps != len(links):
            raise CheckError("%s: non-manifold vertex %s (its %d triangles form "
                             "more than one fan)" % (name, pt(V[vtx]), len(links)))

    # volume by the divergence theorem
    vol6 = F(0)
    for (a, b, c) in T:
        vol6 += dot(V[a], cross(V[b], V[c]))
    vol = vol6 / 6
    if vol <= 0:
        raise CheckError("%s: non-positive volume %s (inward orientation?)"
                         % (name, vol))
    if vol != F(expected_volume):
        raise CheckError("%s: volume %s != expected %s" % (name, vol, expected_volume))

    # Euler characteristic / connected components (reported, not checked)
    parent = list(range(len(V)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for (a, b, c) in T:
        for u in (b, c):
            ra, ru = find(a), find(u)
            if ra != ru:
                parent[ra] = ru
    comps = len(set(find(i) for i in range(len(V))))
    chi = len(V) - len(undirected) + len(T)
    return {"volume": vol, "components": comps, "euler": chi}


# ---------------------------------------------------------------------------
# rectilinear voxel grids

class CellSolid:
    """A union of axis-aligned boxes, rasterised on the rectilinear grid
    spanned by all the boxes' coordinates."""

    def __init__(self):
        self.adds = []   # list of (sign, lo, hi); later entries override

    def box(self, lo, hi):
        self.adds.append((True, tuple(map(F, lo)), tuple(map(F, hi))))

    def carve(self, lo, hi):
        self.adds.append((False, tuple(map(F, lo)), tuple(map(F, hi))))

    def build(self, name):
        axes = [sorted(set([b[1][k] for b in self.adds] + [b[2][k] for b in self.adds]))
                for k in range(3)]
        for (_, lo, hi) in self.adds:
            for k in range(3):
                if not lo[k] < hi[k]:
                    raise CheckError("%s: empty box %s %s" % (name, lo, hi))
        pos = [{c: i for i, c in enumerate(ax)} for ax in axes]
        filled = set()
        for (sign, lo, hi) in self.adds:
            rng = [range(pos[k][lo[k]], pos[k][hi[k]]) for k in range(3)]
            for i in rng[0]:
                for j in rng[1]:
                    for k in rng[2]:
                        if sign:
                            filled.add((i, j, k))
                        else:
                            filled.discard((i, j, k))
        return cells_to_mesh(name, axes, filled)


def cells_to_mesh(name, axes, filled):
    X, Y, Z = axes
    m = Mesh(name)
    volume = F(0)
    for (i, j, k) in sorted(filled):
        x0, x1, y0, y1, z0, z1 = X[i], X[i + 1], Y[j], Y[j + 1], Z[k], Z[k + 1]
        volume += (x1 - x0) * (y1 - y0) * (z1 - z0)
        if (i + 1, j, k) not in filled:     # +x
            m.quad((x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1))
        if (i - 1, j, k) not in filled:     # -x
            m.quad((x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0))
        if (i, j + 1, k) not in filled:     # +y
            m.quad((x0, y1, z0), (x0, y1, z1), (x1, y1, z1), (x1, y1, z0))
        if (i, j - 1, k) not in filled:     # -y
            m.quad((x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1))
        if (i, j, k + 1) not in filled:     # +z
            m.quad((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1))
        if (i, j, k - 1) not in filled:     # -z
            m.quad((x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0))
    return m, volume


def box_mesh(name, lo, hi):
    s = CellSolid()
    s.box(lo, hi)
    return s.build(name)


# ---------------------------------------------------------------------------
# scenes

def scene_box():
    return box_mesh("box_2x3x5", (0, 0, 0), (2, 3, 5))


SEVEN_BOXES = [
    # (lo, hi): all sides >= 1, all distinct sizes, gaps >= 2 (checked below)
    ((0, 0, 0), (1, 1, 1)),
    ((3, 0, 0), (5, 1, 3)),
    ((7, 0, 0), (8.5, 3, 2.5)),
    ((10.5, 0, 0), (13.5, 2, 1.5)),
    ((0, 5, 0), (2, 7, 4)),
    ((4, 5, 0), (8, 6, 2.5)),
    ((10, 5, 0), (13, 8, 3)),
]


def scene_seven_boxes():
    boxes = [(tuple(F(str(c)) for c in lo), tuple(F(str(c)) for c in hi))
             for lo, hi in SEVEN_BOXES]
    sizes = set()
    for lo, hi in boxes:
        size = tuple(hi[k] - lo[k] for k in range(3))
        if min(size) < 1:
            raise CheckError("seven_boxes: side < 1 in %s" % (size,))
        if tuple(sorted(size)) in sizes:
            raise CheckError("seven_boxes: two congruent boxes %s" % (size,))
        sizes.add(tuple(sorted(size)))
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            (la, ha), (lb, hb) = boxes[a], boxes[b]
            # separation along at least one axis by >= 2
            gap = max(max(lb[k] - ha[k], la[k] - hb[k]) for k in range(3))
            if gap < 2:
                raise CheckError("seven_boxes: boxes %d and %d closer than 2" % (a, b))
    m = Mesh("seven_boxes")
    vol = F(0)
    for idx, (lo, hi) in enumerate(boxes):
        bm, bv = box_mesh("box%d" % idx, lo, hi)
        assert len(bm.tris) == 12
        m.add(bm)
        vol += bv
    return m, vol


def scene_l_prism():
    """L = [0,3]x[0,1] u [0,1]x[0,3], extruded z in [0,2]; 20 triangles."""
    m = Mesh("l_prism")
    L = [(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)]   # CCW seen from +z
    z0, z1 = 0, 2
    # hexagon fan from (0,0): each triangle lies inside the L
    fan = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]
    for (a, b, c) in fan:
        m.tri(L[a] + (z1,), L[b] + (z1,), L[c] + (z1,))        # top, normal +z
        m.tri(L[a] + (z0,), L[c] + (z0,), L[b] + (z0,))        # bottom, normal -z
    for i in range(len(L)):
        p, q = L[i], L[(i + 1) % len(L)]
        m.quad(p + (z0,), q + (z0,), q + (z1,), p + (z1,))
    return m, F(5) * 2


def scene_wedge():
    """Cross-section (y,z): (0,0),(2,0),(2,4), extruded x in [0,6]; 8 triangles.
    Faces: bottom z=0, vertical y=2, slanted z=2y, two end triangles x=0, x=6."""
    m = Mesh("wedge")
    x0, x1 = 0, 6
    A, B, C = (0, 0), (2, 0), (2, 4)          # (y, z)

    def P(x, yz):
        return (x, yz[0], yz[1])
    # end caps: (A,B,C) is CCW in the (y,z) plane, i.e. seen from +x
    m.tri(P(x1, A), P(x1, B), P(x1, C))
    m.tri(P(x0, A), P(x0, C), P(x0, B))
    # sides (edge A->B bottom, B->C vertical, C->A slanted)
    for (p, q) in ((A, B), (B, C), (C, A)):
        m.quad(P(x0, p), P(x0, q), P(x1, q), P(x1, p))
    return m, F(1, 2) * 2 * 4 * 6


# castle parameters (integers)
TOWER = 5          # tower footprint side (odd, so both corner cells are merlons)
TOWER_H = 14       # tower body height
WALL_T = 2         # wall thickness
WALL_H = 10        # wall height
MERLON = 1         # merlon size (length, depth, height)
INNER = 13         # courtyard wall length between towers (odd: merlons at both ends)
GATE_W = 5         # gate width (centred in the front wall)
GATE_H = 6         # gate height


def tower_solid(s, x0, y0):
    """Tower [x0,x0+TOWER]x[y0,y0+TOWER]x[0,TOWER_H] with merlons along the
    top perimeter (outer ring of 1x1 cells, every other cell, corners filled)."""
    s.box((x0, y0, 0), (x0 + TOWER, y0 + TOWER, TOWER_H))
    z0, z1 = TOWER_H, TOWER_H + MERLON
    n = TOWER // MERLON
    for t in range(0, n, 2):
        c = t * MERLON
        s.box((x0 + c, y0, z0), (x0 + c + MERLON, y0 + MERLON, z1))                    # front
        s.box((x0 + c, y0 + TOWER - MERLON, z0), (x0 + c + MERLON, y0 + TOWER, z1))    # back
        s.box((x0, y0 + c, z0), (x0 + MERLON, y0 + c + MERLON, z1))                    # left
        s.box((x0 + TOWER - MERLON, y0 + c, z0), (x0 + TOWER, y0 + c + MERLON, z1))    # right


def castle_layout():
    """Towers at the four corners of a square, INNER apart.  Each wall is set back
    by one unit from the towers' outer faces, so it meets a tower face strictly
    inside that face (no edge or vertex of the wall lies on a tower edge)."""
    span = TOWER + INNER            # distance between tower origins
    o = 1                           # wall occupies [o, o + WALL_T] across
    assert 0 < o and o + WALL_T < TOWER
    return span, o


def castle_solid(with_walls=True):
    s = CellSolid()
    span, o = castle_layout()
    origins = [(0, 0), (span, 0), (0, span), (span, span)]
    for (x0, y0) in origins:
        tower_solid(s, x0, y0)
    if not with_walls:
        return s
    a0, a1 = TOWER, span                 # wall runs between the towers
    lo_o, hi_o = o, o + WALL_T           # near side (y or x) of front/left walls
    lo_f, hi_f = span + TOWER - o - WALL_T, span + TOWER - o   # far side walls
    # walls: (axis along which the wall runs, lateral range, which half is outer)
    walls = [
        ("x", (lo_o, hi_o), "low"),      # front wall  (y small), carries the gate
        ("x", (lo_f, hi_f), "high"),     # back wall   (y large)
        ("y", (lo_o, hi_o), "low"),      # left wall   (x small)
        ("y", (lo_f, hi_f), "high"),     # right wall  (x large)
    ]
    for (along, (l0, l1), outer) in walls:
        if along == "x":
            s.box((a0, l0, 0), (a1, l1, WALL_H))
        else:
            s.box((l0, a0, 0), (l1, a1, WALL_H))
        # merlons on the outer half of the wall top, every other unit, starting
        # and ending at the tower faces (INNER odd)
        m0, m1 = (l0, l0 + MERLON) if outer == "low" else (l1 - MERLON, l1)
        for t in range(0, INNER // MERLON, 2):
            c0, c1 = a0 + t * MERLON, a0 + (t + 1) * MERLON
            if along == "x":
                s.box((c0, m0, WALL_H), (c1, m1, WALL_H + MERLON))
            else:
                s.box((m0, c0, WALL_H), (m1, c1, WALL_H + MERLON))
    # gate through the front wall, centred
    g0 = a0 + (INNER - GATE_W) // 2
    s.carve((g0, lo_o, 0), (g0 + GATE_W, hi_o, GATE_H))
    return s


def scene_castle():
    return castle_solid(True).build("castle")


def scene_tower():
    s = CellSolid()
    tower_solid(s, 0, 0)
    return s.build("tower")


def scene_keep():
    # The README's example: a 4x4x4 keep with a merlon on each top corner (castle-like, small).
    s = CellSolid()
    s.box((0, 0, 0), (4, 4, 4))
    for x in (0, 3):
        for y in (0, 3):
            s.box((x, y, 4), (x + 1, y + 1, 5))
    return s.build("keep")


# ---------------------------------------------------------------------------
# figure scenes (paper_figures/): all small rectilinear cell solids

def cells_solid(name, boxes):
    s = CellSolid()
    for lo, hi in boxes:
        s.box(lo, hi)
    return s.build(name)


def scene_exemplar():
    """Fig. 1: a T-shaped prism, bar [0,3]x[0,1]x[0,1] with a unit bump
    [1,2]x[0,1]x[1,2] on top: the bar's ends and the bump's top overlap in
    partial matches (each convex corner matches every other)."""
    return cells_solid("exemplar", [((0, 0, 0), (3, 1, 1)), ((1, 0, 1), (2, 1, 2))])


def scene_castle_wing():
    """Fig. 2: a wall [0,7]x[0,2]x[0,4] with three 1x2x1 merlons (x in [1,2],
    [3,4], [5,6]) and a tower stub [7,10]x[-1,3]x[0,6] that the wall meets
    strictly inside its face x = 7."""
    boxes = [((0, 0, 0), (7, 2, 4)), ((7, -1, 0), (10, 3, 6))]
    boxes += [((x, 0, 4), (x + 1, 2, 5)) for x in (1, 3, 5)]
    return cells_solid("castle_wing", boxes)


# Fig. 6 left: three sculptures of unit cubes, 3 apart along x (cube cells)
SCULPTURES = [
    # S1: a single cube
    ("one cube", [(0, 0, 0)]),
    # S2: an L of three cubes
    ("L of three", [(0, 0, 0), (1, 0, 0), (0, 1, 0)]),
    # S3: three cubes in a row with a fourth on top of the middle one
    ("T of four", [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)]),
]
SCULPTURE_X = [0, 4, 9]       # x offsets: gaps of >= 2 between the sculptures


def scene_sculptures():
    s = CellSolid()
    for (label, cubes), x0 in zip(SCULPTURES, SCULPTURE_X):
        for (i, j, k) in cubes:
            s.box((x0 + i, j, k), (x0 + i + 1, j + 1, k + 1))
    return s.build("sculptures")


def scene_staircase():
    """Fig. 7 middle: three steps of rise 1 and run 1, 2 wide:
    [0,3]x[0,2]x[0,1] u [1,3]x[0,2]x[1,2] u [2,3]x[0,2]x[2,3]."""
    return cells_solid("staircase", [((0, 0, 0), (3, 2, 1)), ((1, 0, 1), (3, 2, 2)),
                                     ((2, 0, 2), (3, 2, 3))])


# The "screw" tetracube (cells (0,0,0), (1,0,0), (1,1,0), (1,1,1)) beside its mirror image under
# x -> -x, moved 5 along x: chiral, so only an improper motion maps one onto the other.
SCREW = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)]


def scene_mirror_pair():
    """The screw tetracube and its mirror image x -> 5 - x (cells x in [3,5]); surface area 36."""
    s = CellSolid()
    for (i, j, k) in SCREW:
        s.box((i, j, k), (i + 1, j + 1, k + 1))
        s.box((4 - i, j, k), (5 - i, j + 1, k + 1))
    return s.build("mirror_pair")


def scene_spiral_staircase():
    """A column [0,1]x[0,1]x[0,4] with four 2x1x1 steps, each the one below turned 90 degrees
    about the column's axis (x, y) = (1/2, 1/2) and raised by 1: a chiral screw pattern."""
    return cells_solid("spiral_staircase", [((0, 0, 0), (1, 1, 4)),
                                            ((1, 0, 0), (3, 1, 1)), ((0, 1, 1), (1, 3, 2)),
                                            ((-2, 0, 2), (0, 1, 3)), ((0, -2, 3), (1, 0, 4))])


def scene_courthouse():
    """Fig. 7 right: a hall [0,7]x[2,5]x[0,3], a row of four 1x1 pillars
    (x in [0,1], [2,3], [4,5], [6,7]; y in [0,1]; z in [0,3]) in front of it and a
    flat roof slab [0,7]x[0,5]x[3,4] on both."""
    boxes = [((0, 2, 0), (7, 5, 3)), ((0, 0, 3), (7, 5, 4))]
    boxes += [((x, 0, 0), (x + 1, 1, 3)) for x in (0, 2, 4, 6)]
    return cells_solid("courthouse", boxes)


def scene_spaceship():
    """Fig. 8 left: hull [0,6]x[0,2]x[0,1], two wings [2,4]x[-2,0]x[0,1] and
    [2,4]x[2,4]x[0,1], a cockpit [4,5]x[0,2]x[1,2] and a tail fin [0,1]x[0,2]x[1,3];
    mirror-symmetric about y = 1; all features of size >= 1."""
    return cells_solid("spaceship", [
        ((0, 0, 0), (6, 2, 1)),
        ((2, -2, 0), (4, 0, 1)), ((2, 2, 0), (4, 4, 1)),
        ((4, 0, 1), (5, 2, 2)),
        ((0, 0, 1), (1, 2, 3)),
    ])


CASCADE = [
    [((0, 0, 0), (4, 3, 1))],                                       # a 4x3x1 slab
    [((0, 0, 0), (4, 3, 1)), ((1, 1, 1), (2, 2, 2))],               # + a cube inside its top
    # + a 2x1x1 bar overhanging the slab's edge x = 4 by 1: at (4,1,1) and (4,2,1) the slab's part
    # {x <= 4, z <= 1} meets the bar's {y >= 1, z >= 1} in saddle vertices (6 edges, 4 octants),
    # a local shape that models 1 and 2 do not have
    [((0, 0, 0), (4, 3, 1)), ((1, 1, 1), (2, 2, 2)), ((3, 1, 1), (5, 2, 2))],
]


def scene_cascade(i):
    return lambda: cells_solid("cascade%d" % (i + 1), CASCADE[i])


SCENES = [
    ("box_2x3x5", scene_box, "box [0,2]x[0,3]x[0,5]"),
    ("seven_boxes", scene_seven_boxes,
     "seven separated axis-aligned boxes, distinct sizes (sides >= 1, gaps >= 2)"),
    ("l_prism", scene_l_prism,
     "L-shaped prism: L = [0,3]x[0,1] u [0,1]x[0,3] extruded z in [0,2], minimal triangulation"),
    ("wedge", scene_wedge,
     "wedge prism, cross-section (y,z) (0,0),(2,0),(2,4) (faces z=0, y=2, z=2y) extruded x in [0,6]"),
    ("castle", scene_castle,
     "castle: four %dx%d towers (h %d, merlons) joined by %d-thick walls (h %d, merlons), gate %dx%d"
     % (TOWER, TOWER, TOWER_H, WALL_T, WALL_H, GATE_W, GATE_H)),
    ("keep", scene_keep, "a 4x4x4 keep with four 1x1x1 corner merlons (the README example)"),
    ("tower", scene_tower,
     "one castle corner tower alone (%dx%dx%d body, %d merlons on top)"
     % (TOWER, TOWER, TOWER_H, 4 * (TOWER // 2))),
    ("exemplar", scene_exemplar, "Fig. 1: T prism, bar 3x1x1 with a unit bump on top"),
    ("castle_wing", scene_castle_wing, "Fig. 2: wall 7x2x4 with 3 merlons and a 3x4x6 tower stub"),
    ("sculptures", scene_sculptures, "Fig. 6: three unit-cube sculptures (one cube, L of 3, T of 4)"),
    ("staircase", scene_staircase, "Fig. 7: three steps (rise 1, run 1, width 2)"),
    ("mirror_pair", scene_mirror_pair,
     "the screw tetracube and its mirror image (x -> 5 - x): chiral, swapped only by reflections"),
    ("spiral_staircase", scene_spiral_staircase,
     "a column with four steps, each turned 90 degrees about it and raised by 1"),
    ("courthouse", scene_courthouse, "Fig. 7: hall 7x3x3, four pillars, roof slab 7x5x1"),
    ("spaceship", scene_spaceship, "Fig. 8: hull, two wings, cockpit, tail fin"),
    ("cascade1", scene_cascade(0), "Fig. 8 cascade: 4x3x1 slab"),
    ("cascade2", scene_cascade(1), "Fig. 8 cascade: slab + a unit cube inside its top"),
    ("cascade3", scene_cascade(2), "Fig. 8 cascade: slab + inner cube + a bar overhanging the slab edge"),
]


def main(argv):
    outdir = argv[1] if len(argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(outdir, exist_ok=True)
    rows = []
    for name, fn, desc in SCENES:
        mesh, vol = fn()
        mesh.name = name
        info = check(mesh, vol)
        # round trip: re-read the written file and re-check it
        path = os.path.join(outdir, name + ".off")
        mesh.write_off(path)
        back = read_off(path, name)
        info2 = check(back, vol)
        assert back.tris == mesh.tris and back.verts == mesh.verts
        lo, hi = mesh.bbox()
        rows.append((name, desc, len(mesh.tris), lo, hi))
        print("%-12s %5d triangles %5d vertices  volume %-6s components %d  euler %d  bbox %s"
              % (name, len(mesh.tris), len(mesh.verts), fmt(info["volume"]),
                 info["components"], info["euler"], bbox_str(lo, hi)))
        assert info2 == info
    if not (1500 <= rows[4][2] <= 2500):
        raise CheckError("castle has %d triangles, outside 1500..2500" % rows[4][2])
    return rows


def bbox_str(lo, hi):
    return "x".join("[%s,%s]" % (fmt(lo[k]), fmt(hi[k])) for k in range(3))


def read_off(path, name):
    with open(path) as f:
        tok = f.read().split()
    assert tok[0] == "OFF"
    nv, nf = int(tok[1]), int(tok[2])
    p = 4
    m = Mesh(name)
    for _ in range(nv):
        v = tuple(F(t) for t in tok[p:p + 3])
        p += 3
        if v in m.index:
            raise CheckError("%s: duplicate vertex %s in file" % (name, v))
        m.index[v] = len(m.verts)
        m.verts.append(v)
    for _ in range(nf):
        assert tok[p] == "3"
        m.tris.append(tuple(int(t) for t in tok[p + 1:p + 4]))
        p += 4
    assert p == len(tok)
    return m


if __name__ == "__main__":
    try:
        main(sys.argv)
    except CheckError as e:
        print("generate.py: CHECK FAILED: %s" % e, file=sys.stderr)
        sys.exit(1)
