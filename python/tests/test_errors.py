# Errors as Python exceptions with the CLI's one-line messages, library warnings as Python
# warnings, and Ctrl-C during a decomposition.
import os
import subprocess
import sys
import textwrap

import pytest

import microtiles
from conftest import BOX, CUBE, SOURCE

DATA = SOURCE / "tests/data"


def cli_error(cli, *args):
    rc, _, err = cli(*args)
    assert rc == 2 and err.startswith("error: ") and err.count("\n") == 1, (rc, err)
    return err[len("error: "):-1]


def test_bad_file_is_value_error_with_the_cli_message(cli):
    for name in ("truncated.off", "bad_index.off", "nan.obj", "unknown.txt"):
        with pytest.raises(ValueError) as e:
            microtiles.Scene.load(DATA / name)
        assert str(e.value) == cli_error(cli, "info", DATA / name)


def test_bad_radius_is_value_error_with_the_cli_message(cli, scratch):
    for r in ("-1", "0", "abc", "1/0"):
        with pytest.raises(ValueError) as e:
            microtiles.decompose(BOX, r=r)
        assert str(e.value) == cli_error(cli, "decompose", BOX, "--r", r, "-o", scratch / "unused")
    with pytest.raises(ValueError, match="invalid --r-rel '-2'"):
        microtiles.decompose(BOX, r_rel=-2)
    with pytest.raises(ValueError, match="give r or r_rel, not both"):
        microtiles.decompose(BOX, r="1/4", r_rel="0.1")
    with pytest.raises(ValueError, match=r"threads must be >= 0"):
        microtiles.decompose(BOX, r="1/4", threads=-1)


def test_bad_arrays(cli, scratch):
    with pytest.raises(ValueError) as e:
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 3)])
    assert str(e.value) == "scene: triangle 0: vertex index 3 out of range (3 vertices)"
    # A coordinate the readers refuse, in the words of the OFF reader.
    off = scratch / "bad_coordinate.off"
    off.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1.2.3 0\n3 0 1 2\n")
    with pytest.raises(ValueError) as e:
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0, 0), (0, "1.2.3", 0)], [(0, 1, 2)])
    assert str(e.value) == "scene: vertex 2: invalid number '1.2.3'"
    assert cli_error(cli, "info", off) == f"{off}: line 5: invalid number '1.2.3'"
    with pytest.raises(ValueError) as e:
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0, 0), (0, "1e99999", 0)], [(0, 1, 2)])
    off.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1e99999 0\n3 0 1 2\n")
    assert str(e.value).replace("scene: vertex 2: ", f"{off}: line 5: ") == cli_error(cli, "info", off)
    with pytest.raises(ValueError, match="vertices: row 1 has 2 entries, expected 3"):
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0)], [(0, 1, 2)])
    with pytest.raises(ValueError, match="not an integer"):
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2.0)])
    with pytest.raises(ValueError, match="non-finite"):
        microtiles.Scene.from_arrays([(0, 0, 0), (1, 0, 0), (0, float("nan"), 0)], [(0, 1, 2)])


def test_unwritable_target_is_os_error(box, scratch):
    blocker = scratch / "a_file"
    blocker.write_text("in the way\n")
    with pytest.raises(OSError) as e:
        box.write(blocker / "out")
    assert str(blocker) in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(OSError):
        box.render_png(blocker / "x.png", size=(40, 30))


def test_library_warnings_become_python_warnings(cli):
    with pytest.warns(microtiles.MicrotilesWarning) as w:
        s = microtiles.Scene.load(DATA / "degenerate.off")
    assert s.dropped_degenerate == 2 and s.triangle_count == 1
    messages = [str(x.message) for x in w]
    rc, _, err = cli("info", DATA / "degenerate.off")
    assert rc == 0
    assert messages and all("warning: " + m in err for m in messages)
    assert any(m.startswith("dropped 2 degenerate triangle(s)") for m in messages)


def test_ctrl_c_stops_a_decomposition():
    # A real SIGINT 1 s into decomposing the castle (a minute of work or more): KeyboardInterrupt soon after,
    # and the module works again afterwards (the stop request is cleared).
    child = textwrap.dedent(f"""
        import os, signal, threading, time
        import microtiles
        signal.signal(signal.SIGINT, signal.default_int_handler)  # also where SIGINT came in ignored
        scene = microtiles.Scene.load({str(SOURCE / "data/castle.off")!r})
        threading.Timer(1, os.kill, (os.getpid(), signal.SIGINT)).start()
        t = time.monotonic()
        try:
            microtiles.decompose(scene)
            print("finished")
        except KeyboardInterrupt:
            print("interrupted after %.1f s" % (time.monotonic() - t))
        print(len(microtiles.decompose({str(BOX)!r}, r="1/4").classes), "classes")
    """)
    p = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("interrupted after ") and float(lines[0].split()[2]) < 30, p.stdout
    assert lines[1] == "3 classes"


def test_more_threads_than_cores_warns(cube):
    with pytest.warns(microtiles.MicrotilesWarning, match=r"^threads=100000: using \d+, the number of cores$"):
        d = microtiles.decompose(CUBE, r="1/4", threads=100000)
    assert len(d.instances) == len(cube.instances)
