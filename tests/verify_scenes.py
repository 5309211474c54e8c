#!/usr/bin/env python3
"""ctest verify_scenes: every small bundled scene, in the four conventions, through `verify`.

    verify_scenes.py CLI

Each scene is decomposed at r = 1/4 and checked by `CLI verify` with a fixed seed (issue 23's
property net: an independent pointwise route, src/analysis/verify.cpp). A case passes when verify exits 0,
reports "pass", and its discrete samples were really checked (soundness, completeness and
classes each checked at least once; completeness may instead be "not decidable here", as on the
wedge, whose discrete points have irrational alignments), so a sampling that misses the discrete
tiles cannot pass silently. The larger scenes are in bench/verify.sh.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = ["box_2x3x5", "l_prism", "wedge", "exemplar", "keep", "staircase", "spiral_staircase", "sculptures",
          "cascade1", "cascade2", "cascade3", "seven_boxes", "mirror_pair", "courthouse"]
CONVENTIONS = [[], ["--oriented"], ["--reflections"], ["--oriented", "--reflections"]]


def main(argv):
    cli = os.path.abspath(argv[1])
    failures = []
    for scene in SCENES:
        mesh = os.path.join("data", scene + ".off")
        for flags in CONVENTIONS:
            name = "%s [%s]" % (scene, " ".join(flags) or "default")
            tmp = tempfile.mkdtemp(prefix="microtiles-verify-")
            try:
                p = subprocess.run([cli, "decompose", mesh, "--r", "1/4", "-o", tmp] + flags, cwd=ROOT,
                                   capture_output=True, text=True)
                if p.returncode != 0:
                    failures.append("%s: decompose exited %d: %s" % (name, p.returncode, p.stderr.strip()[-200:]))
                    continue
                v = subprocess.run([cli, "verify", mesh, tmp, "--samples", "120", "--seed", "1", "--json"], cwd=ROOT,
                                   capture_output=True, text=True)
                try:
                    report = json.loads(v.stdout)
                except ValueError:
                    failures.append("%s: verify exited %d without a JSON report: %s" % (name, v.returncode, v.stderr[-200:]))
                    continue
                checks = report["checks"]
                unchecked = [c for c in ("soundness", "completeness", "classes") if checks[c]["checked"] == 0]
                if unchecked == ["completeness"] and report["not_decidable"] > 0:
                    unchecked = []  # the wedge: its discrete samples need irrational rotations
                if v.returncode != 0 or not report["pass"] or unchecked:
                    failures.append("%s: exit %d, pass %s, unchecked %s, failures %s" % (
                        name, v.returncode, report["pass"], unchecked, report.get("failures", [])[:2]))
                print("%-40s %s" % (name, " ".join("%s %d/%d" % (c, checks[c]["passed"], checks[c]["checked"])
                                                  for c in checks)))
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("verify_scenes: " + f)
    print("verify_scenes: %d cases, %d failed" % (len(SCENES) * len(CONVENTIONS), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
