"""CPU time of the engagement stage for every case of a config, and a dump to compare.

Run: PYTHONPATH=$PWD python benchmarks/bench_engagement.py [config] [--dump out.npz] [--repeat n]
       [--profile out.prof]

The geometry stage runs first (not timed); then :func:`pipeline.stages.case.run_engagement`
is timed per case with ``time.process_time`` (CPU, user + sys of this process: the figure that
does not depend on the machine's load; the issue 11 budget is 0.5 s a case).  ``--dump`` writes
every array of the engagement result (ring teeth, both paths, clash scan) and the summary to one
``.npz``, so two versions of the code can be compared number by number
(``--compare a.npz b.npz`` prints the largest difference of each array).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import logging
import statistics
import time
from dataclasses import fields

import numpy as np


def _arrays(prefix: str, obj, out: dict) -> None:
    for f in fields(obj):
        v = getattr(obj, f.name)
        key = f"{prefix}.{f.name}"
        if isinstance(v, np.ndarray):
            out[key] = v.astype(str) if v.dtype == object else v
        elif hasattr(v, "__dataclass_fields__"):
            _arrays(key, v, out)


def dump_result(name: str, eng, out: dict) -> None:
    """Arrays of one EngagementResult into ``out`` (keys prefixed by the case name)."""
    for i, st in enumerate(eng.teeth):
        _arrays(f"{name}.teeth{i}", st, out)
    _arrays(f"{name}.trajectory", eng.trajectory, out)
    _arrays(f"{name}.rack_trajectory", eng.rack_trajectory, out)
    if eng.clash is not None:
        out[f"{name}.clash.kappa"] = eng.clash.kappa
        out[f"{name}.clash.min_clearance_mm"] = eng.clash.min_clearance_mm
    out[f"{name}.summary"] = np.array(json.dumps(eng.summary(), sort_keys=True, default=float))


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    bad = 0
    if set(a.files) != set(b.files):
        print("keys differ:", sorted(set(a.files) ^ set(b.files)))
        bad += 1
    worst = 0.0
    for k in sorted(set(a.files) & set(b.files)):
        x, y = a[k], b[k]
        if x.shape != y.shape:
            print(f"{k}: shape {x.shape} vs {y.shape}")
            bad += 1
        elif x.dtype.kind in "fc":
            both_inf = np.isinf(x) & np.isinf(y) & (np.sign(x) == np.sign(y))
            same_nan = np.isnan(x) & np.isnan(y)
            d = np.where(both_inf | same_nan, 0.0, np.abs(x - y))
            m = float(np.max(d)) if d.size else 0.0
            worst = max(worst, m)
            if m > 0:
                print(f"{k}: max |diff| {m:.3g}")
        elif x.dtype.kind == "U" and x.ndim == 0 and k.endswith(".summary"):
            sa, sb = json.loads(str(x)), json.loads(str(y))
            worst = max(worst, _json_diff(k, sa, sb))
        elif not np.array_equal(x, y):
            print(f"{k}: {int(np.sum(x != y))} of {x.size} entries differ")
            bad += 1
    print(f"largest numeric difference {worst:.3g}; {bad} non-numeric differences")
    return bad


def _json_diff(key: str, a, b) -> float:
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            print(f"{key}: keys differ {sorted(set(a) ^ set(b))}")
        return max([_json_diff(f"{key}.{k}", a[k], b[k]) for k in set(a) & set(b)], default=0.0)
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            print(f"{key}: length {len(a)} vs {len(b)}")
            return 0.0
        return max(
            [_json_diff(f"{key}[{i}]", x, y) for i, (x, y) in enumerate(zip(a, b, strict=True))], default=0.0
        )
    if isinstance(a, float | int) and isinstance(b, float | int) and not isinstance(a, bool):
        if a == b or (a != a and b != b):
            return 0.0
        d = abs(a - b)
        print(f"{key}: {a!r} vs {b!r} (diff {d:.3g})")
        return d
    if a != b:
        print(f"{key}: {a!r} vs {b!r}")
    return 0.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("config", nargs="?", default="configs/compare.toml")
    ap.add_argument("--dump")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--profile")
    ap.add_argument("--compare", nargs=2)
    args = ap.parse_args()
    if args.compare:
        raise SystemExit(1 if compare(*args.compare) else 0)
    logging.getLogger("pipeline").setLevel(logging.ERROR)
    from pipeline.config import load_config
    from pipeline.stages.case import run_engagement
    from pipeline.stages.geometry import build_geometry

    cfg = load_config(args.config)
    out: dict = {}
    total = 0.0
    prof = cProfile.Profile() if args.profile else None
    for case in cfg.cases:
        geo = build_geometry(case, cfg.generation, cfg.fe)
        times = []
        for _ in range(args.repeat):
            if prof:
                prof.enable()
            t0 = time.process_time()
            eng = run_engagement(case, cfg, geo)
            times.append(time.process_time() - t0)
            if prof:
                prof.disable()
        t = statistics.median(times)
        total += t
        print(f"{case.name:24s} engagement {t:6.3f} s CPU (min {min(times):.3f}, {args.repeat} runs)")
        dump_result(case.name, eng.result, out)
    print(f"{'sum':24s} {total:6.3f} s CPU")
    if args.dump:
        np.savez(args.dump, **out)
    if prof:
        prof.dump_stats(args.profile)


if __name__ == "__main__":
    main()
