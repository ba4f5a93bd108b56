"""Frequency responses of rational transfer functions K̂(s) = num(s)/den(s).

The one place where a model given as coefficients (descending powers of s) is evaluated at
s = jω: by its poles and residues where the poles are distinct (better conditioned than
``polyval`` at high order), by the polynomials where they repeat. It imports nothing of the
package, so that fitting (:mod:`cummins.identify`) and judging (:mod:`cummins.validate`) can
both use it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["den_roots", "evaluate", "evaluate_poles", "model_response", "response_function",
           "remember"]

_ROOTS: dict[bytes, np.ndarray] = {}
_ROOTS_SIZE = 64


def remember(cache: dict, key: Any, value: Any, size: int = 64) -> Any:
    """Store ``cache[key] = value``, first dropping the oldest entry when ``cache`` holds
    ``size``; returns ``value``. The bounded memo of :func:`den_roots` and of the other
    pure functions of a model that the order search asks several times."""
    if len(cache) >= size:
        oldest = next(iter(cache), None)
        if oldest is not None:
            cache.pop(oldest, None)  # (tolerant of another thread's pop)
    cache[key] = value
    return value


def den_roots(den: Any) -> np.ndarray:
    """``np.roots(den)``, remembered for the last few denominators (read-only array).

    One candidate of the order search asks for the poles of the same ``den`` some eight times
    (stability, the metrics, the peak guard, the pole bounds, the passivity screen); np.roots
    is deterministic, so the answer is the same array, bit for bit.
    """
    d = np.asarray(den, dtype=float)
    key = d.tobytes()
    p = _ROOTS.get(key)
    if p is None:
        p = np.roots(d)
        p.setflags(write=False)
        remember(_ROOTS, key, p, _ROOTS_SIZE)
    return p


_RESPONSES: dict[tuple[Any, ...], Any] = {}


def model_response(num: Any, den: Any):
    """ω -> K̂(jω) of :func:`evaluate` for this model (:func:`response_function` with the
    poles of :func:`den_roots`), remembered for the last few models: one candidate of the
    order search is evaluated four to six times (the data, the peak guard, the rise past the
    band, the passivity screen), and the residues are the same each time, bit for bit."""
    num = np.array(num, dtype=float)  # (copies: the function keeps them)
    den = np.array(den, dtype=float)
    key = (num.shape, num.tobytes(), den.shape, den.tobytes())
    f = _RESPONSES.get(key)
    if f is None:
        f = remember(_RESPONSES, key, response_function(num, den, den_roots(den)))
    return f


def evaluate(num: np.ndarray, den: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """K̂(jω) = num(jω)/den(jω) from poles and residues (better conditioned than polyval).

    Parameters
    ----------
    num, den
        Descending coefficients [SI]; deg num < deg den.
    omega
        Frequencies [rad/s].
    """
    return model_response(num, den)(np.asarray(omega, dtype=float))


def evaluate_poles(num: np.ndarray, den: np.ndarray, p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """K̂(jω) of :func:`evaluate` with the poles ``p`` of ``den`` given."""
    return response_function(num, den, p)(w)


def response_function(num: np.ndarray, den: np.ndarray, p: np.ndarray):
    """ω -> K̂(jω) of :func:`evaluate_poles`, with what does not depend on ω (the choice of
    form, the residues) computed once: for callers that evaluate one model many times."""
    sep = np.abs(p[:, None] - p[None, :]) + np.diag(np.full(p.size, np.inf))
    if p.size and sep.min() > 1e-8 * max(np.abs(p).max(), 1e-300):
        r = np.polyval(num, p) / np.polyval(np.polyder(den), p)

        def by_residues(w: np.ndarray) -> np.ndarray:
            s = 1j * w
            return (r[None, :] / (s[:, None] - p[None, :])).sum(axis=1)

        return by_residues

    def by_polynomials(w: np.ndarray) -> np.ndarray:
        s = 1j * w
        return np.polyval(num, s) / np.polyval(den, s)

    return by_polynomials
