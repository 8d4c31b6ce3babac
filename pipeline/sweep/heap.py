"""glibc heap settings for the length of one sweep task.

Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536``
(``distributed.nanny.pre-spawn-environ``) so that freed memory goes back to the
operating system.  Setting any glibc threshold also switches off glibc's dynamic
mmap threshold, which then stays at 128 KiB: every array above 128 KiB (most of an
FE solve's arrays) is a fresh ``mmap`` and its pages are faulted in again on each
allocation.  Measured on the small fe2d point (benchmarks/bench_sweep.py's case):
6-7x the minor page faults of a serial run, 2.2-2.7 s of system time instead of
0.4-0.5 s and 1.5-1.7x the CPU time, in a Dask worker and equally in a serial run
given the same variable.

:func:`task_heap` gives a task the large-allocation behaviour of an untouched
process (fixed thresholds at the values glibc's dynamic rule grows to: mmap above
32 MiB, trim above 64 MiB) and at its end returns the free memory with
``malloc_trim(0)`` and puts the process's own thresholds back, so the worker gives
memory back between tasks as Dask intends.  A process without a fixed trim
threshold (serial, the local pool) is left alone: nothing changes there.
"""

from __future__ import annotations

import ctypes
import logging
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

logger = logging.getLogger(__name__)

# mallopt parameters (glibc malloc.h)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
#: glibc's dynamic mmap threshold rises to DEFAULT_MMAP_THRESHOLD_MAX (32 MiB on 64-bit)
#: and sets the trim threshold to twice it; these fixed values are that steady state.
TASK_MMAP_THRESHOLD_BYTES = 32 << 20
TASK_TRIM_THRESHOLD_BYTES = 64 << 20
#: glibc's mmap threshold when the dynamic rule is off and none is given
_DEFAULT_MMAP_THRESHOLD_BYTES = 128 << 10

_lock = threading.Lock()
_active = 0  # tasks inside task_heap in this process (a worker may run several threads)


def _libc():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt  # noqa: B018 - glibc only (musl has no mallopt)
        libc.malloc_trim  # noqa: B018
    except (OSError, AttributeError):
        return None
    return libc


def _env_bytes(name: str, default: int | None) -> int | None:
    value = os.environ.get(name)
    if value is None:
        return default
    try:
        return int(value)
    except ValueError:
        return None


def fixed_trim_threshold() -> bool:
    """True when this process runs with a fixed glibc trim threshold (Dask's nanny)."""
    return "MALLOC_TRIM_THRESHOLD_" in os.environ


@contextmanager
def task_heap() -> Iterator[bool]:
    """Large allocations as in an untouched process for the block; yields whether it
    changed anything (only on glibc with ``MALLOC_TRIM_THRESHOLD_`` set)."""
    global _active
    libc = _libc() if fixed_trim_threshold() else None
    if libc is None:
        yield False
        return
    with _lock:
        if _active == 0:
            ok = libc.mallopt(_M_MMAP_THRESHOLD, TASK_MMAP_THRESHOLD_BYTES) and libc.mallopt(
                _M_TRIM_THRESHOLD, TASK_TRIM_THRESHOLD_BYTES
            )
            if not ok:  # pragma: no cover - glibc refused a documented value
                logger.warning(
                    "mallopt refused the task heap thresholds; the task runs as the process is set"
                )
        _active += 1
    try:
        yield True
    finally:
        with _lock:
            _active -= 1
            if _active == 0:
                trim = _env_bytes("MALLOC_TRIM_THRESHOLD_", None)
                mmap = _env_bytes("MALLOC_MMAP_THRESHOLD_", _DEFAULT_MMAP_THRESHOLD_BYTES)
                libc.malloc_trim(0)  # the task's free memory back to the system, as Dask wants
                if trim is not None:
                    libc.mallopt(_M_TRIM_THRESHOLD, trim)
                if mmap is not None:
                    libc.mallopt(_M_MMAP_THRESHOLD, mmap)
