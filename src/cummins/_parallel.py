"""The per-coupling fits on several cores (forked worker processes).

The couplings of a body are fitted independently (pure functions of their inputs),
so :func:`cummins.fit_radiation` can hand them to worker processes. What this module keeps
true:

- **Same results.** Each worker runs the same code on the same data with BLAS limited to one
  thread, and the results come back in the order of the items.
- **Same messages.** Warnings raised in a worker are recorded there and raised again in the
  parent, in item order. (Log records go to the handlers the worker inherited.)
- **Same errors.** An item that fails in a worker is run again in the parent, so the caller
  gets the genuine exception with its traceback, not a pickled copy.
- **No oversubscription, no nesting.** ``"auto"`` uses the cores this process may run on,
  at most one per item; a worker that calls back into a parallel routine runs it serially.
- **No fork of a threaded process by default.** Forking a process in which other Python
  threads run (a Jupyter kernel, a test runner's I/O threads, a GUI) can deadlock the child
  on a lock one of them held, so ``"auto"`` stays serial there; an explicit number of workers
  is obeyed.

Only the ``fork`` start method is used: the task and its data are inherited, not pickled
(user-supplied weight callables need not be picklable), and a worker starts in milliseconds.
Where ``fork`` is not available (Windows, or macOS where it is unsafe) everything runs serially.
``benchmarks/bench_fit.py`` measures the gain against ``workers=1`` in the same run.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["available_cores", "resolve_workers", "run_items"]

log = logging.getLogger(__name__)

#: Fewer items than this are run serially under ``"auto"`` (starting workers costs more).
MIN_PARALLEL_ITEMS = 3

_task: Callable[[Any], Any] | None = None
_in_worker = False


def available_cores() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _fork_ok() -> bool:
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


def resolve_workers(workers: Any, n_items: int, min_items: int = MIN_PARALLEL_ITEMS) -> int:
    """The number of processes to use for ``n_items`` items (1: serial in this process).

    ``workers`` is ``"auto"`` (or None), or an int ≥ 1. Anything else is a
    :class:`ValueError` naming the option. Under ``"auto"``, fewer than ``min_items`` items
    run serially (2 suits items of seconds each).
    """
    if workers is None or (isinstance(workers, str) and workers == "auto"):
        if (_in_worker or not _fork_ok() or n_items < min_items
                or threading.active_count() > 1):
            return 1
        return max(1, min(available_cores(), n_items))
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be 'auto' or an int >= 1, got {workers!r}")
    if _in_worker or not _fork_ok():
        return 1
    return min(int(workers), max(n_items, 1))


def _run_one(index: int) -> tuple[int, bool, Any, list[tuple[Any, ...]]]:
    assert _task is not None
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        try:
            value, ok = _task(index), True
        except Exception:  # re-run in the parent for the genuine exception
            value, ok = None, False
    caught = [(w.message, w.category, w.filename, w.lineno) for w in got]
    return index, ok, value, caught


def _init_worker() -> None:
    global _in_worker
    _in_worker = True
    # Ctrl-C goes to the whole process group: the parent turns it into KeyboardInterrupt and
    # stops the pool; a worker that handled it too would print its own traceback
    # ("Process ForkPoolWorker-2: ...") over the parent's one-line message
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_items(func: Callable[[Any], Any], items: Sequence[Any], workers: Any = "auto", *,
              min_items: int = MIN_PARALLEL_ITEMS,
              progress: Callable[[int, int, int], None] | None = None) -> list[Any]:
    """``[func(item) for item in items]``, on ``resolve_workers(workers, len(items),
    min_items)`` processes; ``progress(done, total, index)`` is called in this process as each
    item finishes."""
    global _task
    n = resolve_workers(workers, len(items), min_items)
    if n <= 1:
        out = []
        for k, item in enumerate(items):
            out.append(func(item))
            if progress is not None:
                progress(k + 1, len(items), k)
        return out
    from threadpoolctl import threadpool_limits

    _task = lambda k: func(items[k])  # noqa: E731 - inherited by the forked workers
    try:
        ctx = multiprocessing.get_context("fork")
        # one BLAS thread per worker: set here, inherited through fork (the parent only waits)
        with threadpool_limits(limits=1), ctx.Pool(processes=n, initializer=_init_worker) as pool:
            # which items are slow is unknown: chunks of one keep the load balanced
            got = []
            for res in pool.imap_unordered(_run_one, range(len(items)), chunksize=1):
                got.append(res)
                if progress is not None:
                    progress(len(got), len(items), res[0])
            done = sorted(got, key=lambda r: r[0])
    except OSError as exc:  # no processes to be had (limits, memory): do the work here
        log.info("parallel run not possible (%s): running %d items serially", exc, len(items))
        return [func(item) for item in items]
    finally:
        _task = None
    out = []
    for k, ok, value, caught in done:
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
        out.append(value if ok else func(items[k]))
    return out
