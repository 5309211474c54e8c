# microtiles.set_progress: the library's stages reach Python from the calling thread.
import pytest

import microtiles
from conftest import SOURCE

KEEP = SOURCE / "data/keep.off"
# The exact engine's stages in the order of SPEC §2 (src/pipeline/decompose.cpp).
# "congruent parts" looks for separated copies first (the keep is one part: the whole scene follows).
STAGES = ["congruent parts", "candidates", "slippage", "regions and overlay", "instances", "adjacency",
          "classes", "docking images", "slippable classes"]


@pytest.fixture
def events():
    seen = []
    microtiles.set_progress(lambda *event: seen.append(event))
    yield seen
    microtiles.set_progress(None)


def test_every_stage_in_order_each_ending_complete(events):
    microtiles.decompose(KEEP, r="1/4", threads=1)
    stages = []
    for stage, done, total, finished in events:
        if not stages or stages[-1] != stage:
            stages.append(stage)
        assert total == 0 or 0 <= done <= total
    assert stages == STAGES  # each stage reported once, in order
    ends = {stage: (done, total) for stage, done, total, finished in events if finished}
    assert list(ends) == STAGES
    # The keep (a 4x4x4 box with four 1x1x1 merlons) has 11 planes: bottom, top, four sides, the
    # merlons' top z = 5 and their four inner side planes x = 1, x = 3, y = 1, y = 3; one sheet
    # each in the default convention, all of them done at the end.
    assert ends["slippage"] == (11, 11)
    assert ends["regions and overlay"] == (11, 11)
    assert ends["candidates"] == (0, 0)  # not counted


def test_a_raising_callback_stops_the_call_and_the_module_goes_on():
    class Stop(Exception):
        pass

    def stop(stage, done, total, finished):
        raise Stop(stage)

    microtiles.set_progress(stop)
    try:
        with pytest.raises(Stop):
            microtiles.decompose(KEEP, r="1/4")
    finally:
        microtiles.set_progress(None)
    d = microtiles.decompose(KEEP, r="1/4")
    assert len(d.classes) == 6


def test_true_draws_lines_on_stderr(capsys):
    microtiles.set_progress(True)
    try:
        microtiles.decompose(KEEP, r="1/4")
    finally:
        microtiles.set_progress(None)
    err = capsys.readouterr().err
    assert "\r\x1b[K[microtiles] slippage 11/11\n" in err
    assert "\r\x1b[K[microtiles] slippable classes\n" in err
    microtiles.decompose(KEEP, r="1/4")
    assert capsys.readouterr().err == ""  # off again: nothing


def test_set_progress_refuses_other_values():
    with pytest.raises(TypeError):
        microtiles.set_progress("yes")
