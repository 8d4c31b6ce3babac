"""Progress display of ``run``: per-case stage lines with the time left, on stderr.

A value (pickled into the worker processes, which report through their copy), so
whatever it knows across processes it reads from the run folder: a case is finished
when its ``metrics.json`` exists, and that file's ``wall_time_s`` is the case's time.
The time left is

    (cases left - running cases x fraction done of the current case) x T / running

with T the mean time of the finished cases (before the first one finishes: the
current case's time so far over its fraction done).  The fraction done of a case
comes from rough stage shares (``STAGE_SHARES``: estimated from the work, the mesh
levels' DOFs growing four-fold per level and the ring about as large as the finest
level; not measured per config), so the first estimate is rough and it sharpens as
cases finish.

Every line also goes to the run log (logging); the display itself is shown only on
an interactive terminal and not with ``--quiet``.  Library code never prints: the
stages call this through the ``progress(case, stage)`` callback.
"""

from __future__ import annotations

import json
import logging
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

#: rough share of one 2D case's wall time per stage (with the ring): geometry,
#: engagement (with its 3.5 s clash scan), three mesh levels (DOFs x4 per level), the
#: whole ring and the outputs after it; a guide for the first estimate only
STAGE_SHARES = {
    "geometry": 0.03,
    "engagement kinematics": 0.07,
    "FE level 1": 0.03,
    "FE level 2": 0.08,
    "FE level 3": 0.30,
    "whole ring": 0.40,
    "contact": 9.0,
    "done": 0.09,
}
#: ``contact`` (with ``[contact] enabled``): about 90 % of a case's time, so nine times the
#: rest: the default comparison's summed stage times were contact 1034 s of 1138 s (the
#: 2026-12-22 note), a Z_f 200 two-case run 291 s of 318 s per case (measured)


def _stage_key(stage: str) -> str:
    m = re.match(r"FE level (\d+)/\d+", stage)
    if m:
        return f"FE level {m.group(1)}"
    if stage.startswith("contact"):  # "contact (whole ring, 0, 54 N m)", "contact: ..."
        return "contact"
    return stage.split(":")[0]  # "whole ring: solve" -> "whole ring"


def contact_fraction(stage: str, torques_nm: tuple[float, ...] = ()) -> float:
    """Share of the contact stage done when its part ``stage`` starts ("contact: ...",
    told by :func:`pipeline.contact.ring.solve_ring_contact`): the condensation takes
    about 40 % (Schur complement and dense inverse), the torques 40 % between them, the
    root stresses the rest (the 2026-12-22 profile of a default case)."""
    part = stage.split(":", 1)[1].strip() if ":" in stage else ""
    if not part or part.startswith("ring mesh"):
        return 0.0
    if part.startswith("condensing"):
        return 0.05
    if part.startswith("wave generator"):
        return 0.45
    if part.startswith("root stresses"):
        return 0.9
    m = re.match(r"(-?[0-9.eE+-]+) N m", part)
    if m:
        ts = sorted(set((0.0, *(float(t) for t in torques_nm))), key=abs)
        t = float(m.group(1))
        i = min(range(len(ts)), key=lambda j: abs(ts[j] - t)) if ts else 0
        return 0.5 + 0.4 * i / max(len(ts), 1)
    return 0.0


def fraction_done(
    stage: str,
    *,
    with_ring: bool = True,
    with_contact: bool = False,
    contact_torques_nm: tuple[float, ...] = (),
) -> float | None:
    """Share of a case's time spent before ``stage`` starts (None for unknown stages)."""
    order = [k for k in STAGE_SHARES if (with_ring or k != "whole ring") and (with_contact or k != "contact")]
    key = _stage_key(stage)
    if key not in order:
        return None
    total = sum(STAGE_SHARES[k] for k in order)
    before = sum(STAGE_SHARES[k] for k in order[: order.index(key)])
    if key == "contact":
        before += STAGE_SHARES["contact"] * contact_fraction(stage, contact_torques_nm)
    return before / total


def time_left_s(
    *, cases: int, finished_s: list[float], running: int, fraction: float, elapsed_s: float
) -> float | None:
    """Seconds left for the run (see the module docstring); None when not yet estimable."""
    left = cases - len(finished_s)
    if left <= 0:
        return 0.0
    running = max(1, min(running, left))
    if finished_s:
        per_case = sum(finished_s) / len(finished_s)
    elif fraction > 0.05:
        per_case = elapsed_s / fraction
    else:
        return None
    return max(0.0, (left - running * fraction) * per_case / running)


def format_duration(seconds: float) -> str:
    """``45 s``, ``3 min 10 s``, ``1 h 05 min``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


@dataclass
class ConsoleProgress:
    """``progress(case, stage)`` for ``run``: a line per stage with the run's time left.

    ``show``: write the lines to stderr (the CLI sets it for a terminal without
    ``--quiet``); the run log gets them either way.
    """

    start_epoch_s: float
    folder: Path | None = None
    cases: tuple[str, ...] = ()
    jobs: int = 1
    with_ring: bool = True
    show: bool = True
    with_contact: bool = False
    contact_torques_nm: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        self._case_start: dict[str, float] = {}

    def _finished(self) -> list[float]:
        out = []
        for name in self.cases:
            p = Path(self.folder) / name / "metrics.json" if self.folder else None
            if p is not None and p.is_file():
                try:
                    out.append(float(json.loads(p.read_text(encoding="utf-8")).get("wall_time_s")))
                except (ValueError, TypeError, OSError):
                    continue
        return out

    def eta_text(self, case: str, stage: str) -> str:
        """``[2/5 cases done, about 3 min 10 s left]`` (empty when not estimable)."""
        if not self.cases or self.folder is None:
            return ""
        now = time.time()
        if stage == "geometry" or case not in self._case_start:
            self._case_start[case] = now
        frac = fraction_done(
            stage,
            with_ring=self.with_ring,
            with_contact=self.with_contact,
            contact_torques_nm=self.contact_torques_nm,
        )
        if frac is None:
            return ""
        finished = self._finished()
        left = time_left_s(
            cases=len(self.cases),
            finished_s=finished,
            running=self.jobs,
            fraction=frac,
            elapsed_s=now - self._case_start[case],
        )
        done = f"{len(finished)}/{len(self.cases)} cases done"
        return f"[{done}" + (f", about {format_duration(left)} left]" if left is not None else "]")

    def __call__(self, case: str, stage: str) -> None:
        eta = self.eta_text(case, stage)
        line = f"[{time.time() - self.start_epoch_s:7.1f} s] {case}: {stage}" + (f"  {eta}" if eta else "")
        logging.getLogger("pipeline.run").info("%s: %s%s", case, stage, f"  {eta}" if eta else "")
        if self.show:
            print(line, file=sys.stderr, flush=True)


def interactive(stream=None) -> bool:
    """True when ``stream`` (stderr) is a terminal."""
    stream = stream or sys.stderr
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
