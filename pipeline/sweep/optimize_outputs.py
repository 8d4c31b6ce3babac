"""What an optimisation leaves: trials table, history or Pareto-front plot, best designs.

``trials.csv`` / ``trials.parquet`` (one row per trial: state, parameters, objective
values, constraint values, feasible, status, error, cache key), ``history.png`` (one
objective: value per trial and the best feasible so far) or ``pareto.png`` (several:
the first two objectives of every feasible trial, the feasible Pareto front marked),
``optimize.json`` and, per best design, ``best/<trial>.toml`` (its resolved config)
and ``best/<trial>/`` (``run`` on it: every case file and ``report.html``), made by the
caller's ``rerun`` (the CLI passes :func:`pipeline.cli.optimize.rerun_design`: the
``run`` command lives above this package, which must not import it).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from pipeline import artifacts


def _feasible(t) -> bool:
    return all(c <= 0 for c in t.user_attrs.get("constraints", []))


def trial_rows(study, spec) -> list[dict]:
    """One plain row per trial."""
    con_names = spec.constraints.names()
    rows = []
    for t in study.trials:
        row = {"trial": t.number, "state": t.state.name}
        row.update({p.path: t.params.get(p.path) for p in spec.parameters})
        for o, v in zip(spec.objectives, t.values or [None] * len(spec.objectives), strict=True):
            row[o.column] = v
        for n, v in zip(con_names, t.user_attrs.get("constraints", [None] * len(con_names)), strict=True):
            row[f"constraint_{n}"] = v
        row["feasible"] = t.state.name == "COMPLETE" and _feasible(t)
        row["status"] = t.user_attrs.get("status")
        row["error"] = t.user_attrs.get("error")
        row["cache_key"] = t.user_attrs.get("cache_key")
        rows.append(row)
    return rows


def pareto_front(points: list[tuple[int, list[float]]], signs: list[float]) -> list[int]:
    """Trial numbers not dominated by another (``signs`` +1 minimise, -1 maximise)."""
    keyed = [(n, [s * v for s, v in zip(signs, vals, strict=True)]) for n, vals in points]
    front = []
    for n, a in keyed:
        dominated = any(
            all(x <= y for x, y in zip(b, a, strict=True)) and any(x < y for x, y in zip(b, a, strict=True))
            for m, b in keyed
            if m != n
        )
        if not dominated:
            front.append(n)
    return front


def best_trials(study, spec) -> list:
    """Feasible complete trials, best first: by the objective, or the Pareto front by the first."""
    signs = [1.0 if o.direction == "minimize" else -1.0 for o in spec.objectives]
    ok = [t for t in study.trials if t.state.name == "COMPLETE" and _feasible(t)]
    if len(spec.objectives) == 1:
        return sorted(ok, key=lambda t: signs[0] * t.values[0])
    front = set(pareto_front([(t.number, t.values) for t in ok], signs))
    return sorted((t for t in ok if t.number in front), key=lambda t: signs[0] * t.values[0])


def _plot(study, spec, out: Path, best: list) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    if not done:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    feas = [t for t in done if _feasible(t)]
    infeas = [t for t in done if not _feasible(t)]
    if len(spec.objectives) == 1:
        o = spec.objectives[0]
        ax.plot([t.number for t in feas], [t.values[0] for t in feas], "o", ms=4, label="feasible")
        ax.plot(
            [t.number for t in infeas],
            [t.values[0] for t in infeas],
            "x",
            ms=5,
            c="#b2182b",
            label="infeasible",
        )
        sign = 1.0 if o.direction == "minimize" else -1.0
        run, xs, ys = math.inf, [], []
        for t in sorted(feas, key=lambda t: t.number):
            run = min(run, sign * t.values[0])
            xs.append(t.number)
            ys.append(sign * run)
        if xs:
            ax.step(xs, ys, where="post", c="k", lw=1, label="best feasible so far")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"{o.column} ({o.direction})")
        path = out / "history.png"
    else:
        o1, o2 = spec.objectives[:2]
        ax.plot(
            [t.values[0] for t in feas], [t.values[1] for t in feas], "o", ms=4, c="#777", label="feasible"
        )
        ax.plot(
            [t.values[0] for t in infeas],
            [t.values[1] for t in infeas],
            "x",
            ms=5,
            c="#b2182b",
            label="infeasible",
        )
        fr = sorted(best, key=lambda t: t.values[0])
        ax.plot(
            [t.values[0] for t in fr],
            [t.values[1] for t in fr],
            "o-",
            ms=6,
            c="#2166ac",
            label="Pareto front",
        )
        ax.set_xlabel(f"{o1.column} ({o1.direction})")
        ax.set_ylabel(f"{o2.column} ({o2.direction})")
        path = out / "pareto.png"
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    artifacts.write_figure(path, fig, dpi=110)
    plt.close(fig)
    return path


def write_best_config(path: Path, base: dict, params: dict, config: Path) -> None:
    """The resolved config of one design as TOML (loads back to the same RunConfig)."""
    import tomli_w

    from pipeline.sweep.spec import build_points

    cfg = build_points(base, None, config, [params], ids=["best"])[0].config
    doc = cfg.model_dump(mode="json", exclude_none=True)
    doc["description"] = f"best design of {config.name}: " + ", ".join(
        f"{k} = {v!r}" for k, v in params.items()
    )
    artifacts.write_text(path, tomli_w.dumps(doc))


def write_study_outputs(
    study,
    spec,
    base: dict,
    config: Path,
    out: Path,
    emit: Callable[[str], None],
    *,
    rerun: Callable[..., int] | None = None,
) -> dict:
    """Table, plot, best-design configs and their full runs; returns the summary.

    ``rerun(config_path, run_dir, *, with_ring)`` runs one best design and returns its
    exit status; without it (None) the best designs' configs are written, not run.
    """
    from pipeline.sweep.outputs import write_table

    rows = trial_rows(study, spec)
    write_table(rows, out, "trials")
    best = best_trials(study, spec)
    plot = _plot(study, spec, out, best)
    summary = {
        "trials": len(rows),
        "complete": sum(r["state"] == "COMPLETE" for r in rows),
        "feasible": sum(r["feasible"] for r in rows),
        "failed": sum(r["state"] == "FAIL" for r in rows),
        "sampler": type(study.sampler).__name__,
        "objectives": [o.model_dump() for o in spec.objectives],
        "best": [{"trial": t.number, "params": t.params, "values": t.values} for t in best],
        "plot": plot.name if plot else None,
        "reruns": [],
    }
    todo = best[: spec.rerun_best]
    if todo:
        (out / "best").mkdir(exist_ok=True)
    for t in todo:
        cfg_path = out / "best" / f"trial{t.number:04d}.toml"
        run_dir = out / "best" / f"trial{t.number:04d}"
        if run_dir.exists():  # re-run already (a resumed study that found the same best)
            summary["reruns"].append({"trial": t.number, "folder": str(run_dir), "status": "exists"})
            continue
        write_best_config(cfg_path, base, dict(t.params), config)
        if rerun is None:
            emit(f"best design trial {t.number}: {t.params} -> {t.values}; config {cfg_path} (not run)")
            summary["reruns"].append({"trial": t.number, "config": str(cfg_path), "status": "not run"})
            continue
        emit(f"best design trial {t.number}: {t.params} -> {t.values}; full run in {run_dir}")
        rc = rerun(cfg_path, run_dir, with_ring=spec.rerun_ring)
        summary["reruns"].append({"trial": t.number, "folder": str(run_dir), "exit_status": rc})
    artifacts.write_text(out / "optimize.json", json.dumps(summary, indent=2, default=str) + "\n")
    return summary
