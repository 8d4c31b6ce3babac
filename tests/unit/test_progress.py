"""The run's progress display: stage fractions, time left, where it is shown."""

from __future__ import annotations

import json

import pytest

from pipeline.cli.progress import ConsoleProgress, format_duration, fraction_done, time_left_s


def test_fraction_done_follows_the_stage_order():
    assert fraction_done("geometry") == 0.0
    fr = [
        fraction_done(s)
        for s in (
            "engagement kinematics",
            "FE level 1/3 (size factor 2)",
            "FE level 3/3",
            "whole ring",
            "done",
        )
    ]
    assert fr == sorted(fr) and 0 < fr[0] and fr[-1] < 1
    # without the ring its share is left out: the levels weigh more of the case
    assert fraction_done("FE level 3/3", with_ring=False) > fraction_done("FE level 3/3")
    assert fraction_done("something else") is None
    # with contact on, its stage (about 90 % of a case) comes after the ring: the ring is
    # then reached at a tenth of the case, and the contact stage's lines are recognised
    f_ring = fraction_done("whole ring: solve", with_contact=True)
    assert f_ring == pytest.approx(0.51 / 10.0, rel=1e-12)  # shares before it 0.51 of 10.0
    assert fraction_done("contact (whole ring, 0, 54, 108 N m)", with_contact=True) == pytest.approx(0.091)
    assert fraction_done("contact (whole ring, 0 N m)") is None  # not a stage without contact
    assert fraction_done("done", with_contact=True) == pytest.approx(9.91 / 10.0)


def test_time_left_by_hand():
    # 4 cases, 2 finished at 100 s each, one running at half way, serial:
    # (4 - 2 - 0.5) x 100 s = 150 s
    assert time_left_s(
        cases=4, finished_s=[100.0, 100.0], running=1, fraction=0.5, elapsed_s=50.0
    ) == pytest.approx(150.0)
    # two workers share the rest: (2 - 2 x 0.5) x 100 / 2 = 50 s
    assert time_left_s(
        cases=4, finished_s=[100.0, 100.0], running=2, fraction=0.5, elapsed_s=50.0
    ) == pytest.approx(50.0)
    # nothing finished: the current case's pace, 40 s for 0.2 -> 200 s a case; 3 x 200 - 40 = 560 s
    assert time_left_s(cases=3, finished_s=[], running=1, fraction=0.2, elapsed_s=40.0) == pytest.approx(
        560.0
    )
    assert time_left_s(cases=3, finished_s=[], running=1, fraction=0.0, elapsed_s=1.0) is None
    assert time_left_s(cases=2, finished_s=[1.0, 2.0], running=1, fraction=0.0, elapsed_s=0.0) == 0.0
    assert (
        format_duration(45) == "45 s"
        and format_duration(190) == "3 min 10 s"
        and format_duration(3900) == "1 h 05 min"
    )


def test_lines_go_to_stderr_only_when_shown(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "metrics.json").write_text(json.dumps({"wall_time_s": 120.0}))
    shown = ConsoleProgress(0.0, folder=tmp_path, cases=("a", "b"), jobs=1, show=True)
    shown("b", "geometry")
    shown("b", "whole ring")
    out, err = capsys.readouterr()
    assert out == ""  # never on stdout (the results table is)
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "b: whole ring" in lines[1] and "1/2 cases done, about" in lines[1]
    quiet = ConsoleProgress(0.0, folder=tmp_path, cases=("a", "b"), show=False)
    quiet("b", "geometry")
    assert capsys.readouterr() == ("", "")


def test_sub_stages_take_their_stage_share():
    # "whole ring: solve" (the ring's own steps) counts as the whole-ring stage
    assert fraction_done("whole ring: solve") == fraction_done("whole ring")


def test_the_fraction_moves_through_the_contact_stage():
    # the contact stage (nine tenths of a case) told its parts: the fraction done must
    # grow through them, not stay at the stage's start while the time runs (the time
    # left then grew to "about 1 h 57 min" on a 10-minute run)
    from pipeline.cli.progress import fraction_done

    kw = dict(with_ring=True, with_contact=True, contact_torques_nm=(0.0, 54.0, 108.0, 216.0))
    parts = [
        "contact (whole ring, 0, 54, 108, 216 N m)",
        "contact: ring mesh",
        "contact: condensing the ring onto 9292 contact DOFs",
        "contact: wave generator state",
        "contact: 0 N m",
        "contact: 54 N m",
        "contact: 108 N m",
        "contact: 216 N m",
        "contact: root stresses",
        "done",
    ]
    f = [fraction_done(p, **kw) for p in parts]
    assert f[0] == f[1]  # the stage line and its first part start together
    assert all(b > a for a, b in zip(f[1:-1], f[2:], strict=True))
    assert 0.0 < f[0] < 0.2 and f[-1] < 1.0
