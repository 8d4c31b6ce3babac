"""Bad input, extremes and kills: one clean line and exit 2, never a traceback (issue 12,
items 6 to 17).  Each case here reproduced a traceback, a hang or a wrong status on main
before the fix; the comment beside it names the item."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest

from pipeline.cli.main import main, one_line
from pipeline.config import MAX_EXTENDS_DEPTH, load_config
from pipeline.errors import ConfigError, GeometryError, MeshError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SMALL = CONFIGS / "small.toml"
CTC = '[[cases]]\nname = "x"\n[cases.profile]\nfamily = "ctc"\n'


def _cfg(tmp_path: Path, body: str, name: str = "c.toml") -> Path:
    p = tmp_path / name
    p.write_text(f'extends = "{SMALL.as_posix()}"\n{body}\n', encoding="utf-8")
    return p


def _cli(capsys, argv: list[str]) -> tuple[int, str]:
    rc = main(argv)
    err = capsys.readouterr().err
    return rc, err


def _assert_one_line(err: str) -> None:
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and "\x1b" not in err


# ---- item 12: strict types, finite numbers, field paths, escaped keys -----------------


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ('[gear]\nmodule_mm = "0.5"', "gear.module_mm = '0.5': Input should be a valid number (got str"),
        ('[gear]\nz_flexspline = "100"', "gear.z_flexspline = '100': Input should be a valid integer"),
        ("[fe]\nteeth = true", "fe.teeth = True: Input should be a valid integer (got bool"),
        ("[fe]\nlevels = 2.0", "fe.levels = 2.0: Input should be a valid integer"),
        ("[fe]\nw0_mm = inf", "fe.w0_mm = inf: must be a finite number"),
        ("[fe]\ntorque_nm = nan", "fe.torque_nm = nan: must be a finite number"),
        ("[fe3d]\nmax_memory_gb = inf", "fe3d.max_memory_gb = inf: must be a finite number"),
        ("[contact]\ntorques_nm = [0.0, nan]", "contact.torques_nm: torques [nan] outside"),
        ('[contact]\ntorques_nm = ["1"]', "contact.torques_nm[0] = '1'"),
        ("[fatigue]\nreliability = nan", "fatigue.reliability = nan"),
    ],
)
def test_no_coercion_and_finite_numbers(tmp_path, body, needle):
    # main coerced "0.5" -> 0.5, "100" -> 100, true -> 1 and passed inf/nan (item 12)
    with pytest.raises(ConfigError) as exc:
        load_config(_cfg(tmp_path, body))
    assert needle in str(exc.value)
    assert "\n" not in str(exc.value)


def test_a_key_with_a_newline_or_escape_is_one_escaped_line(tmp_path, capsys):
    # main printed a two-line error and the raw ESC byte of the key (item 12)
    cfg = _cfg(tmp_path, '"a\\nb\\u001b[31m" = 1')
    rc, err = _cli(capsys, ["profile", str(cfg), "--out", str(tmp_path / "o")])
    assert rc == 2
    _assert_one_line(err)
    assert '"a\\nb\\u001b[31m" = 1: unknown key' in err
    assert one_line("x\ny\x1b") == "x\\ny\\x1b"


def test_nested_arrays_and_a_long_extends_chain_are_one_line(tmp_path):
    # main: RecursionError tracebacks for 2000 nested arrays and 1100 extends files (item 7)
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(ConfigError, match="nested too deeply"):
        load_config(deep)
    for i in range(1100):
        parent = f'extends = "c{i + 1}.toml"\n' if i < 1099 else ""
        (tmp_path / f"c{i}.toml").write_text(parent)
    with pytest.raises(ConfigError, match=f"allowed: at most {MAX_EXTENDS_DEPTH}"):
        load_config(tmp_path / "c0.toml")


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        (CTC + "tip_edge_radius_mm = 1e300", "profile.tip_edge_radius_mm = 1e+300: allowed"),  # OverflowError
        (CTC + "radius_b_mm = 1e300", "profile.radius_b_mm = 1e+300: allowed"),  # OverflowError
        (CTC + "radius_a_mm = 1e30", "profile.radius_a_mm = 1e+30: allowed"),  # MemoryError, 103 PiB
        (
            CTC + "addendum_coef = 1e-323",
            "addendum_coef = 1e-323: Input should be greater than or equal to 0.1",
        ),
        (
            CTC + "pressure_angle_deg = 0.001",
            "pressure_angle_deg = 0.001: Input should be greater than or equal to 1",
        ),
        (
            "[generation]\nspacing_coef = 1e-6",
            "spacing_coef = 1e-06: Input should be greater than or equal to 0.0001",
        ),
        ("[gear]\ntip_radius_mm = 1e300", "gear.tip_radius_mm = 1e+300: allowed within 5 m"),
        (
            "[gear]\ncs_tip_radius_mm = 30",
            "gear.cs_tip_radius_mm = 30: allowed within 5 m",
        ),  # said tip_radius_mm
        (
            "[fe]\nrim_thickness_mm = 1e-300",
            "fe.rim_thickness_mm = 1e-300: allowed 0.05 m",
        ),  # bare gmsh Exception
        ("[fe]\nw0_mm = 1e6", "fe.w0_mm = 1e+06: allowed at most 0.1 x pitch radius"),  # report TypeError
        ("[fe]\ncontact_radius_mm = 1e-300", "fe.contact_radius_mm = 1e-300: allowed within 3 m"),
        ("[fe]\ncontact_radius_mm = 1e6", "fe.contact_radius_mm = 1e+06: allowed within 3 m"),
        ("[fe]\nface_width_mm = 1e-9", "fe.face_width_mm = 1e-09: allowed at least 0.1 m"),  # singular
        (
            "[fe]\nengagement_tolerance_mm = 0",
            "engagement_tolerance_mm = 0: Input should be greater than or equal",
        ),
        (
            "[fe]\npatch_width_coef = 1e-9",
            "patch_width_coef = 1e-09: Input should be greater than or equal to 0.01",
        ),
    ],
)
def test_unbounded_fields_are_bounded_by_the_construction(tmp_path, body, needle):
    # item 8 and F10/F13: each of these crashed or exhausted the machine on main
    with pytest.raises(ConfigError) as exc:
        load_config(_cfg(tmp_path, body))
    assert needle in str(exc.value), str(exc.value)


def test_envelope_refinement_has_a_work_limit(monkeypatch):
    # item 8: a stretched envelope (pressure angle near 0) refined until 4.2 GB on main;
    # the limit lowered here so that the shipped CTC trips it (it needs ~1e3 points)
    from pipeline.geometry import generate
    from pipeline.geometry.ctc import build_ctc_rack

    monkeypatch.setattr(generate, "MAX_ENVELOPE_POINTS", 500)
    rack = build_ctc_rack(0.5, spacing_mm=0.0025)
    with pytest.raises(GeometryError, match="needs more than 500 points"):
        generate.generate_tooth(rack, 100)


# ---- items 9, 10, 11: checked before anything is written --------------------------------


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        # item 11: exit 1 and a folder after the other cases' FE on main
        (
            CTC + "tip_edge_radius_mm = 5.0",
            "cases[0] (name 'x', family 'ctc'): profile / gear: CTC: tip_edge_radius_mm = 5",
        ),
        # item 9: PARDISO out of memory, reported as a rigid-body mode
        ("[fe]\nlevels = 5", "fe.levels = 5"),
        # item 9: gmsh past 300 s with no progress
        ("[fe]\nsize_factor = 0.001", "allowed at most 3e+06"),
        ("[fe]\nfillet_factor = 1e-6\nfloor_coef = 1e-9", "fe.floor_coef = 1e-09"),
        # item 10: "not on the flank" after the engagement stage
        ("[fe]\ncontact_radius_mm = 26.4", "fe.contact_radius_mm = 26.4: not on the flank; allowed: between"),
    ],
)
def test_run_refuses_before_writing(tmp_path, capsys, body, needle):
    out = tmp_path / "out"
    rc, err = _cli(capsys, ["run", str(_cfg(tmp_path, body)), "--out", str(out), "--no-ring"])
    assert rc == 2
    _assert_one_line(err)
    assert needle in err, err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]


def test_profile_geometry_errors_name_the_case_and_the_field(tmp_path, capsys):
    # item 12: main's geometry errors named neither the case nor where the value came from
    body = "[gear]\ncs_tip_radius_mm = 25.6"  # beyond the CS pitch radius 25.5 mm
    rc, err = _cli(capsys, ["profile", str(_cfg(tmp_path, body)), "--out", str(tmp_path / "o")])
    assert rc == 2
    _assert_one_line(err)
    assert "cases[0] (name 'ctc', family 'ctc'): profile / gear: cs_tip_radius_mm = 25.6 must lie" in err


def test_a_missing_backend_is_a_config_error(tmp_path, capsys):
    # item 10: ModuleNotFoundError (scikit-sparse) deep in the solve on main
    from pipeline.fe.solve import available_backends

    if "cholmod" in available_backends():
        pytest.skip("scikit-sparse is installed here")
    rc, err = _cli(
        capsys, ["run", str(_cfg(tmp_path, '[fe]\nbackend = "cholmod"')), "--out", str(tmp_path / "o")]
    )
    assert rc == 2 and "fe.backend = 'cholmod': not installed here" in err
    _assert_one_line(err)


def test_mesh_size_check_names_the_fields():
    from pipeline.config import FEConfig
    from pipeline.geometry.segment import build_segment
    from pipeline.stages.fe2d import check_2d_size
    from pipeline.stages.geometry import build_geometry

    cfg = load_config(SMALL)
    g = build_geometry(cfg.cases[0], cfg.generation, cfg.fe)
    seg = build_segment(g.flexspline, 5, None)
    assert 2e4 < check_2d_size(g.flexspline, FEConfig(), seg, []) < 2e6  # default: ~3e5 (measured 2.9e5)
    with pytest.raises(MeshError, match=r"fe.size_factor = 0.01, fe.levels = 3"):
        check_2d_size(g.flexspline, FEConfig(size_factor=0.01), seg, [])


# ---- item 14: output folders ------------------------------------------------------------


@pytest.mark.parametrize("out", ["/proc/x", "{cfg}/sub", "/proc/self/nonexistent/deeper"])
def test_unwritable_out_is_one_line(tmp_path, capsys, out):
    cfg = _cfg(tmp_path, "")
    rc, err = _cli(capsys, ["profile", str(cfg), "--out", out.format(cfg=cfg)])
    assert rc == 2, err
    _assert_one_line(err)
    assert "--out" in err


# ---- item 15: report inputs -------------------------------------------------------------


@pytest.mark.parametrize("name", ["../../../../etc", "/etc", "..", "a/b", 3])
def test_report_never_takes_a_case_name_as_a_path(tmp_path, capsys, name):
    (tmp_path / "summary.json").write_text(json.dumps({"cases": [{"case": name, "status": "ok"}]}))
    rc, err = _cli(capsys, ["report", str(tmp_path)])
    assert rc == 2
    _assert_one_line(err)
    assert "not a case name" in err


def test_report_builder_claim_matches_the_template():
    from pipeline.report import build

    template = (Path(build.__file__).parent / "templates" / "report.html.j2").read_text()
    assert (
        template.count("<script>") == 1 and "src=" not in template.split("<script>")[1].split("</script>")[0]
    )
    assert "one small inline script" in build.__doc__


def test_a_report_rebuilt_after_a_run_died_while_reporting_says_so():
    # item 17: main showed "completed" (and "writing report") for a run killed while reporting
    from pipeline.report.inputs import run_status

    man = {"status": "writing report", "cases_status": "completed", "pid": os.getpid()}
    assert run_status(man) == "completed"  # the run's own report
    assert run_status({**man, "pid": -1}).startswith("ended while writing the report")


# ---- items 16, 17: signals and workers ----------------------------------------------------


def test_sigterm_on_profile_removes_its_staged_folder(tmp_path, capsys, monkeypatch):
    # item 17: main left a hidden .partial folder behind
    from pipeline import export

    real = export.write_geometry_outputs

    def write_then_term(*a, **kw):
        real(*a, **kw)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(export, "write_geometry_outputs", write_then_term)
    out = tmp_path / "out"
    rc, err = _cli(capsys, ["profile", str(SMALL), "--out", str(out)])
    assert rc == 128 + signal.SIGTERM and "interrupted (SIGTERM)" in err
    assert list(tmp_path.iterdir()) == []  # no out, no .out.*.partial
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # main restores the handler


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_run_records_how_it_ended(tmp_path, capsys, monkeypatch, sig):
    # item 17: SIGTERM left status "running" with no end time on main
    import pipeline.stages.run as stages_run

    def interrupted(*a, **kw):
        os.kill(os.getpid(), sig)
        # the Python-level handler runs at the interpreter's next check point, which a C
        # call such as AssertionError() is not: a sleep is cut short by the signal and
        # the handler raises there
        time.sleep(10)
        raise AssertionError("the signal must interrupt")  # pragma: no cover

    monkeypatch.setattr(stages_run, "run_all", interrupted)
    # a process started in the background by a non-interactive shell inherits SIGINT
    # ignored (and the run rightly keeps it so): give the test the terminal's default
    if sig == signal.SIGINT:
        old = signal.signal(signal.SIGINT, signal.default_int_handler)
    out = tmp_path / "out"
    try:
        rc, _ = _cli(capsys, ["run", str(SMALL), "--out", str(out), "--no-ring"])
    finally:
        if sig == signal.SIGINT:
            signal.signal(signal.SIGINT, old)
    assert rc == 128 + sig
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["end_utc"] and "cases_status" not in man
    assert man["error"] == f"interrupted by {signal.Signals(sig).name}"


def test_workers_die_with_their_parent(tmp_path):
    # item 16: after kill -9 of the parent, main's workers finished every case and idled
    import subprocess
    import time

    script = tmp_path / "parent.py"
    script.write_text(
        "import multiprocessing, os, sys, time\n"
        "from concurrent.futures import ProcessPoolExecutor\n"
        "from pipeline.stages.run import _worker_init\n"
        "if __name__ == '__main__':\n"
        "    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn'),\n"
        "                               initializer=_worker_init, initargs=(os.getpid(),))\n"
        "    print(pool.submit(os.getpid).result(), flush=True)\n"
        "    pool.submit(time.sleep, 600)\n"
        "    time.sleep(600)\n"
    )
    repo = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([repo, os.environ.get("PYTHONPATH", "")])}
    parent = subprocess.Popen(
        [sys.executable, str(script)], stdout=subprocess.PIPE, text=True, cwd=repo, env=env
    )
    try:
        worker = int(parent.stdout.readline())
        parent.kill()  # SIGKILL: no cleanup in the parent at all
        parent.wait(10)
        deadline = time.monotonic() + 10  # PDEATHSIG is immediate; the watchdog polls every 1 s
        while time.monotonic() < deadline:
            try:
                os.kill(worker, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            os.kill(worker, signal.SIGKILL)
            pytest.fail("the worker outlived its parent")
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait(10)
        parent.stdout.close()


def test_no_queued_case_starts_after_an_interrupt(tmp_path):
    # item 17: after Ctrl-C with --jobs 2 a queued case still started on main
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    from pipeline.stages.run import _stop_pool, _worker_init

    pool = ProcessPoolExecutor(
        1, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init, initargs=(os.getpid(),)
    )
    running = pool.submit(time.sleep, 30)
    queued = pool.submit(os.mkdir, str(tmp_path / "queued-case-ran"))  # in the call queue already
    time.sleep(0.2)
    procs = list(pool._processes.values())
    t0 = time.monotonic()
    _stop_pool(pool)
    assert time.monotonic() - t0 < 10 and not any(p.is_alive() for p in procs)
    time.sleep(0.5)
    assert not (tmp_path / "queued-case-ran").exists()
    assert running.done() or running.cancelled()
    assert queued.done() or queued.cancelled()


# ---- item 13: user surfaces ---------------------------------------------------------------

SURFACE_RUN = '[fe3d]\nenabled = true\nmesher = "pytetwild"\nsurface_path = "{path}"\n'


def test_surface_path_is_relative_to_the_config(tmp_path, monkeypatch):
    # main resolved it against the working directory, unlike extends
    sub = tmp_path / "cfgs"
    sub.mkdir()
    cfg = _cfg(sub, SURFACE_RUN.format(path="parts/tooth.stl"))
    monkeypatch.chdir(tmp_path)
    assert Path(load_config(cfg).fe3d.surface_path) == sub / "parts" / "tooth.stl"


@pytest.mark.parametrize(
    ("obj", "needle"),
    [
        (None, "cannot read surface"),  # missing file: exit 1 and a full folder on main
        ("v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n", "vertex 2 = [0.0, 1.0, nan] is not finite"),  # "flat in z"
        (
            "v 0 0 0\nv 1 0 inf\nv 0 1 1\nf 1 2 3\n",
            "vertex 1 = [1.0, 0.0, inf] is not finite",
        ),  # "plane misses"
    ],
)
def test_a_bad_surface_is_refused_before_writing(tmp_path, capsys, recwarn, obj, needle):
    surf = tmp_path / "s.obj"
    if obj is not None:
        surf.write_text(obj)
    out = tmp_path / "out"
    rc, err = _cli(capsys, ["run", str(_cfg(tmp_path, SURFACE_RUN.format(path="s.obj"))), "--out", str(out)])
    assert rc == 2, err
    _assert_one_line(err)
    assert "fe3d.surface_path" in err and needle in err, err
    assert not out.exists()
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_a_signal_ignored_on_purpose_stays_ignored(tmp_path, capsys, monkeypatch):
    # nohup ignores SIGHUP: the CLI's handler must not turn a hangup into an interrupt
    import pipeline.cli.profile as profile_cli

    seen = {}

    def fake_run(args):
        seen["hup"] = signal.getsignal(signal.SIGHUP)
        seen["term"] = signal.getsignal(signal.SIGTERM)
        return 0

    monkeypatch.setattr(profile_cli, "run", fake_run)
    old = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        assert main(["profile", str(SMALL), "--out", str(tmp_path / "o")]) == 0
    finally:
        signal.signal(signal.SIGHUP, old)
    assert seen["hup"] is signal.SIG_IGN and seen["term"] is not signal.SIG_DFL


def test_ctc_whose_arc_misses_the_root_line_is_a_geometry_error_not_a_nan():
    # found by the hypothesis set (valid types): m 0.1, alpha 1.76 deg, dedendum 1.76,
    # addendum 0.1 put the root line more than R_a below arc a's centre: sqrt of a negative
    import warnings

    from pipeline.errors import GeometryError
    from pipeline.geometry.ctc import build_ctc_rack

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(GeometryError, match="arc a .* lies wholly above the tool root line"):
            build_ctc_rack(
                0.1,
                pressure_angle_deg=1.7552871146316087,
                addendum_coef=0.1,
                dedendum_coef=1.7552871146316087,
                clearance_coef=0.0,
            )


def test_missing_extends_with_a_newline_in_its_name_is_one_line(tmp_path):
    # found by the fuzz set: the path was printed raw, newline and all
    from pipeline.config import load_config

    p = tmp_path / "c.toml"
    p.write_text('extends = "a\\nb"\n', encoding="utf-8")
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert "\n" not in str(err.value) and "config file not found" in str(err.value)
