"""One BLAS thread inside the MIMO passivity and common-pole routines.

Their linear algebra is many small problems (pencils of a few hundred states, least-distance
programmes, batched eigenvalue problems of 2-12 DOFs), where OpenBLAS's thread pool costs more
than it gains. ``benchmarks/bench_threads.py`` on 2 cores: barge MIMO enforcement 2.95 s wall /
5.74 s CPU with the default threads against 2.04 s / 2.04 s with one; semisub ``fit_compact``
equal wall time, 1.65x less CPU. (The per-coupling fits are left alone: equal within the
machine's scatter.) The limit applies only while a wrapped call runs and is restored afterwards
(:mod:`threadpoolctl`); nested calls reuse the outer limit.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

_state = threading.local()
#: Set False to let BLAS use its default thread pool (``benchmarks/bench_threads.py`` compares).
ENABLED = True


def single_blas_thread(func: F) -> F:
    """Decorator: run ``func`` with BLAS/OpenMP limited to one thread (re-entrant)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if not ENABLED or getattr(_state, "depth", False):
            return func(*args, **kwargs)
        from threadpoolctl import threadpool_limits

        _state.depth = 1
        try:
            with threadpool_limits(limits=1):
                return func(*args, **kwargs)
        finally:
            _state.depth = 0

    return wrapper  # type: ignore[return-value]
