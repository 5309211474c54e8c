# Shared fixtures: the bundled scenes, decompositions computed once per session, and the CLI (the
# tests compare the module's numbers and messages with what `microtiles` itself prints).
import json
import os
import pathlib
import shutil
import subprocess

import pytest

import microtiles

SOURCE = pathlib.Path(os.environ.get("MICROTILES_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
CUBE = SOURCE / "tests/data/cube_quads.off"  # [1/2, 2]^3, quad faces
BOX = SOURCE / "data/box_2x3x5.off"          # [0, 2] x [0, 3] x [0, 5]
L_PRISM = SOURCE / "data/l_prism.off"


@pytest.fixture(scope="session")
def scratch(tmp_path_factory):
    root = os.environ.get("MICROTILES_SCRATCH")
    if root:  # emptied first: nothing a test finds there is left from an earlier run
        shutil.rmtree(root, ignore_errors=True)
        pathlib.Path(root).mkdir(parents=True)
        return pathlib.Path(root)
    return tmp_path_factory.mktemp("microtiles")


@pytest.fixture(scope="session")
def cli():
    """Runs the microtiles CLI: (exit code, stdout, stderr)."""
    exe = os.environ.get("MICROTILES_CLI")
    if not exe:
        pytest.skip("MICROTILES_CLI is not set (ctest sets it to the CLI of this build)")

    def run(*args):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_decomposition(cli, scratch):
    """decomposition.json and the folder the CLI writes for MESH at r = 1/4."""

    def run(mesh, *flags):
        out = scratch / ("cli-" + pathlib.Path(mesh).stem + "".join(flags).replace("-", "_"))
        rc, _, err = cli("decompose", mesh, "--r", "1/4", "--threads", "1", *flags, "-o", out)
        assert rc == 0, err
        return json.loads((out / "decomposition.json").read_text()), out

    return run


@pytest.fixture(scope="session")
def box():
    return microtiles.decompose(microtiles.Scene.load(BOX), r="1/4", threads=1)


@pytest.fixture(scope="session")
def cube():
    return microtiles.decompose(CUBE, r="1/4")
