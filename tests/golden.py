#!/usr/bin/env python3
"""ctest golden_outputs (checked build only, see CMakeLists.txt): the outputs are a contract.

    golden.py CLI [--update] [--only SUBSTRING]

For every case of tests/golden/cases.txt (scene, flags, threads) it runs
`CLI decompose SCENE --exact-boundaries FLAGS --threads N -o TMP` from the repository root (so the
"input" field is a relative path) and hashes, with SHA-256:
  * decomposition.json without stats.seconds (parsed and dumped again sorted, so key order and
    whitespace do not matter, while every number and string does);
  * tiles.ply and boundaries.json byte for byte.
It compares them with tests/golden/outputs.sha256 and fails, naming every case that differs.
`--update` rewrites that file instead: a commit that changes an output does it on purpose, in a
commit of its own that says why.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "tests", "golden", "cases.txt")
HASHES = os.path.join(ROOT, "tests", "golden", "outputs.sha256")


def cases():
    """(key, scene, flags, threads) per line `scene | flags | threads`; # starts a comment."""
    out = []
    with open(CASES) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            scene, flags, threads = (part.strip() for part in line.split("|"))
            key = "%s [%s] threads=%s" % (scene, flags or "default", threads)
            out.append((key, scene, flags.split(), threads))
    return out


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def json_digest(path):
    with open(path) as f:
        d = json.load(f)
    d.get("stats", {}).pop("seconds", None)
    text = json.dumps(d, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def run(cli, scene, flags, threads, tmp):
    cmd = [cli, "decompose", scene, "--exact-boundaries", "--threads", threads, "-o", tmp] + flags
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-300:]))
    return {
        "decomposition.json": json_digest(os.path.join(tmp, "decomposition.json")),
        "tiles.ply": digest(os.path.join(tmp, "tiles.ply")),
        "boundaries.json": digest(os.path.join(tmp, "boundaries.json")),
    }


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    cli = os.path.abspath(argv[1])
    update = "--update" in argv
    only = argv[argv.index("--only") + 1] if "--only" in argv else None
    want = {}
    if os.path.exists(HASHES):
        with open(HASHES) as f:
            for line in f:
                if line.strip():
                    h, name = line.rstrip("\n").split("  ", 1)
                    want[name] = h
    got, failures = {}, []
    for key, scene, flags, threads in cases():
        if only and only not in key:
            continue
        tmp = tempfile.mkdtemp(prefix="microtiles-golden-")
        try:
            for name, h in run(cli, scene, flags, threads, tmp).items():
                entry = "%s: %s" % (key, name)
                got[entry] = h
                if not update and want.get(entry) != h:
                    failures.append("%s: %s, expected %s" % (entry, h[:16], (want.get(entry) or "nothing")[:16]))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if update:
        if only:
            want.update(got)
            got = want
        with open(HASHES, "w") as f:
            for entry in sorted(got):
                f.write("%s  %s\n" % (got[entry], entry))
        print("wrote %d hashes to %s" % (len(got), HASHES))
        return 0
    missing = [e for e in want if e not in got and not only]
    for m in missing:
        failures.append("%s: not produced (case removed from cases.txt?)" % m)
    for f in failures:
        print("golden: " + f)
    print("golden: %d outputs checked, %d differ" % (len(got), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
