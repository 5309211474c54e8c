#!/usr/bin/env python3
"""Writes paper_figures/README.md from the manifest of make_figures.sh (Python 3 stdlib only).

    figures_readme.py MANIFEST README [--no-voxel]

MANIFEST has one tab-separated line per decomposition: figure, scene, r, method, directory, png,
extra options (of the voxel baseline).
Every number in the README is read from the directory's decomposition.json (and, for the Fig. 6
sculptures, from its tiles.ply); nothing is typed in.
"""

import importlib.util
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

CAPTIONS = {
    "Fig. 1": "A small exemplar with overlapping partial matches (a T-shaped prism: the bar's ends "
              "and the bump's top corners match each other) and its microtiles, coloured by class.",
    "Fig. 2": "A castle wing (wall with merlons meeting a tower stub) decomposed into microtiles "
              "w.r.t. r-symmetry; the colours indicate the class of the tiles.",
    "Fig. 6": "Simple models: three unit-cube sculptures decomposed jointly (S = S1 u S2 u S3; the "
              "classes met by each sculpture are listed below), and seven boxes in one scene "
              "(each box has 3 microtiles: faces, edges, corners).",
    "Fig. 7": "Castle, keep, staircase and courthouse-like building. With the exact engine every "
              "point of the surface belongs to a tile: there is no grey unassigned area.",
    "Fig. 8": "A spaceship-like model, and a cascade of models of increasing complexity: the newly "
              "added parts create new tiles.",
}
ORDER = ["Fig. 1", "Fig. 2", "Fig. 6", "Fig. 7", "Fig. 8"]
# The paper's reported times of its voxel prototype (Sec. 8, Core 2 Quad Q9400), by scene.
PAPER_TIMES = {"seven_boxes": "≈ 1 min", "sculptures": "≈ 10 min", "staircase": "18 min",
               "courthouse": "40 min", "castle": "≈ 1 h"}
KINDS = ("planar", "extrusion", "discrete")


def load_generator():
    spec = importlib.util.spec_from_file_location("generate", os.path.join(ROOT, "data", "generate.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def summary(directory):
    """The table's numbers for one decomposition directory."""
    with open(os.path.join(directory, "decomposition.json")) as f:
        d = json.load(f)
    classes = {k: 0 for k in KINDS}
    for c in d["classes"]:
        classes[c["kind"]] = classes.get(c["kind"], 0) + 1
    instances = {k: 0 for k in KINDS}
    for i in d["instances"]:
        instances[i["kind"]] = instances.get(i["kind"], 0) + 1
    st = d["stats"]
    return {
        "triangles": st["triangles"],
        "r": d["r"],
        "method": d.get("method", "exact"),
        "classes": classes,
        "n_classes": len(d["classes"]),
        "instances": instances,
        "n_instances": len(d["instances"]),
        "motions": st.get("fo_motions", len(d["transforms"])),  # microtiles/2: "transforms" is compact
        "seconds": st["seconds"]["total"] if isinstance(st["seconds"], dict) else st["seconds"],
        "kind_of_class": {c["id"]: c["kind"] for c in d["classes"]},
    }


def read_tiles_ply(path):
    """(vertices, [(v0, v1, v2, instance, class)]) of an ASCII tiles.ply (src/io/export.cpp)."""
    with open(path) as f:
        lines = f.read().split("\n")
    nv = nf = 0
    i = 0
    while lines[i] != "end_header":
        w = lines[i].split()
        if w[:2] == ["element", "vertex"]:
            nv = int(w[2])
        if w[:2] == ["element", "face"]:
            nf = int(w[2])
        i += 1
    i += 1
    verts = [tuple(float(t) for t in lines[i + k].split()[:3]) for k in range(nv)]
    faces = []
    for k in range(nf):
        w = [int(t) for t in lines[i + nv + k].split()[:6]]
        assert w[0] == 3
        faces.append(tuple(w[1:6]))
    return verts, faces


def sculpture_classes(directory, gen):
    """For each sculpture of data/sculptures.off, the set of classes with a face inside its x range."""
    ranges = []
    for (label, cubes), x0 in zip(gen.SCULPTURES, gen.SCULPTURE_X):
        xs = [x0 + c[0] for c in cubes]
        ranges.append((label, min(xs), max(xs) + 1))
    verts, faces = read_tiles_ply(os.path.join(directory, "tiles.ply"))
    found = [set() for _ in ranges]
    for (a, b, c, inst, cls) in faces:
        x = (verts[a][0] + verts[b][0] + verts[c][0]) / 3
        hits = [k for k, (_, lo, hi) in enumerate(ranges) if lo <= x <= hi]
        if len(hits) != 1:
            raise SystemExit("figures_readme.py: a tile face at x = %g is in no sculpture" % x)
        found[hits[0]].add(cls)
    return [(label, sorted(s)) for (label, _, _), s in zip(ranges, found)]


def rel(path, readme):
    return os.path.relpath(path, os.path.dirname(os.path.abspath(readme))).replace(os.sep, "/")


def main(argv):
    manifest, readme = argv[1], argv[2]
    no_voxel = "--no-voxel" in argv[3:]
    rows = []
    with open(manifest) as f:
        for line in f:
            if line.strip():
                fig, scene, r, method, directory, png, extra = line.rstrip("\n").split("\t")
                rows.append(dict(fig=fig, scene=scene, r=r, method=method, dir=directory, png=png,
                                 extra=extra, s=summary(directory)))
    out = []
    out.append("# Paper figures, regenerated")
    out.append("")
    out.append("Generated by `paper_figures/make_figures.sh` (do not edit: every number below is read "
               "from the decompositions' `decomposition.json`). Scenes come from `data/generate.py` "
               "(see `data/README.md`); each is decomposed with the exact engine, "
               "`microtiles decompose data/SCENE.off --r R`, unoriented (the paper's convention), proper "
               "motions only, and drawn with `microtiles render DIR --views iso,top --size 960x480` (the Fig. 6 scenes: `--views iso`; colours by class: "
               "planar tiles grey, extrusion tiles yellow, discrete classes from a fixed palette).")
    out.append("")
    out.append("Regenerate: `paper_figures/make_figures.sh [BUILD_BIN]` (or `cmake --build BUILD --target "
               "paper_figures`); `--small` runs only the smallest scenes (the ctest `paper_figures_small`).")
    out.append("")
    for fig in ORDER:
        fr = [r for r in rows if r["fig"] == fig]
        if not fr:
            continue
        out.append("## " + fig)
        out.append("")
        out.append(CAPTIONS[fig])
        out.append("")
        exact = [r for r in fr if r["method"] == "exact"]
        voxel = {r["scene"]: r for r in fr if r["method"] == "voxel"}
        for r in exact:
            s = r["s"]
            title = "%s (r = %s): %d classes, %d instances" % (r["scene"], r["r"], s["n_classes"],
                                                             s["n_instances"])
            if fig == "Fig. 7" and r["scene"] in voxel:
                v = voxel[r["scene"]]
                out.append("| exact: %s | voxel baseline (`microtiles voxel --r %s%s`): %d classes, "
                           "%d instances, %d unassigned |" % (
                               title, v["r"], (" " + v["extra"]) if v["extra"] else "",
                               v["s"]["n_classes"], v["s"]["n_instances"],
                               v["s"]["instances"].get("unassigned", 0)))
                out.append("|---|---|")
                out.append("| ![%s](%s) | ![%s voxel](%s) |" % (r["scene"], rel(r["png"], readme),
                                                              r["scene"], rel(v["png"], readme)))
            else:
                out.append("**%s**" % title)
                out.append("")
                out.append("![%s](%s)" % (r["scene"], rel(r["png"], readme)))
            out.append("")
            if r["scene"] == "sculptures":
                gen = load_generator()
                kinds = s["kind_of_class"]
                out.append("Classes met by each sculpture (jointly decomposed):")
                out.append("")
                for label, cls in sculpture_classes(r["dir"], gen):
                    by = {k: sum(1 for c in cls if kinds[c] == k) for k in KINDS}
                    out.append("- %s: %d classes (%s), ids %s" % (
                        label, len(cls), ", ".join("%s %d" % (k, by[k]) for k in KINDS),
                        ", ".join(str(c) for c in cls)))
                out.append("")
        cascade = [r for r in exact if r["scene"].startswith("cascade")]
        if cascade:
            out.append("Classes along the cascade: %s; discrete classes: %s." % (
                " -> ".join("%s %d" % (r["scene"], r["s"]["n_classes"]) for r in cascade),
                " -> ".join(str(r["s"]["classes"]["discrete"]) for r in cascade)))
            out.append("")
        if fig == "Fig. 7" and no_voxel:
            out.append("_The voxel baseline panel is added when the CLI has a `voxel` subcommand; this "
                       "build has none._")
            out.append("")
    out.append("## Table")
    out.append("")
    out.append("| figure | scene | method | triangles | r | classes (planar / extrusion / discrete) "
               "| instances (planar / extrusion / discrete) | motions | seconds | paper (voxel prototype) |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        s = r["s"]

        def by_kind(counts):
            text = " / ".join(str(counts[k]) for k in KINDS)
            extra = sorted(k for k in counts if k not in KINDS and counts[k])
            return text + "".join(" + %d %s" % (counts[k], k) for k in extra)
        paper = PAPER_TIMES.get(r["scene"], "") if s["method"] == "exact" else ""
        out.append("| %s | %s | %s | %d | %s | %d (%s) | %d (%s) | %d | %.1f | %s |" % (
            r["fig"], r["scene"], s["method"] + ((" " + r["extra"]) if r["extra"] else ""),
            s["triangles"], s["r"], s["n_classes"], by_kind(s["classes"]),
            s["n_instances"], by_kind(s["instances"]), s["motions"], s["seconds"], paper))
    out.append("")
    if any(r["method"] == "voxel" for r in rows):
        out.append("Voxel rows: the baseline of the paper's prototype on the same scene and r; "
                   "`unassigned` is the grey area the exact engine does not have.")
        out.append("")
    out.append("`seconds`: the engine's own total wall time (`stats.seconds.total`, so it includes any contention), on the machine "
               "that ran the script; `motions`: the distinct rigid motions of the decomposition "
               "(`stats.fo_motions`: the identity and every motion of some F_o); `paper`: the time the paper reports for its voxel "
               "prototype on its own model of that scene (Sec. 8, a Core 2 Quad Q9400), for scale only.")
    out.append("")
    os.makedirs(os.path.dirname(os.path.abspath(readme)), exist_ok=True)
    with open(readme, "w", newline="\n") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    main(sys.argv)
