"""The thread policy of a shared machine: one torch thread per process, no OpenMP spinning.

On 2 cores shared with other processes, torch's default (a thread per core, spinning between
parallel regions) made 2D inference 20x slower under load: the spinning threads wait for cores
that other processes hold. Parallelism comes from worker processes instead (``privnav run
--workers``, vector envs). ``PRIVNAV_THREADS`` raises the count for a process that has the
machine to itself; training commands take ``--threads``.
"""

from __future__ import annotations

import os

THREADS_ENV = "PRIVNAV_THREADS"


def quiet_openmp() -> None:
    """Ask OpenMP to sleep, not spin, when idle; effective only before torch is first imported
    (the CLI and the runner's workers call it first), so it only fills unset variables."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    os.environ.setdefault("OMP_NUM_THREADS", os.environ.get(THREADS_ENV, "1"))


def configure_threads(threads: int | None = None) -> int:
    """Set torch's intra-op threads: ``threads``, else ``PRIVNAV_THREADS``, else 1. Returns it."""
    quiet_openmp()
    import torch

    n = int(threads if threads is not None else os.environ.get(THREADS_ENV, "1"))
    if n < 1:
        raise ValueError(f"threads must be >= 1, got {n}")
    torch.set_num_threads(n)
    return n
