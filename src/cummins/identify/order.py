"""Order selection (8.3.3): from n = 2 upward, judging A, B and K, with the peak guard.

The stopping rule of the MATLAB toolbox stops when *either* R²(A) or R²(B) passes and returns
OrdMax + 1 when nothing passes. Here an order is accepted only when

- R²(A) ≥ ``r2_min`` **and** R²(B) ≥ ``r2_min`` **and** relerrK ≤ ``tolerance``,
- the model is stable after the stabilisation step (8.3.4),
- on the dense grid 1e-4…1e3 rad/s, max|K̂(jω)| ≤ 1.1 · max|K(jω_data)| (fits that
  "win" on the data points with poles far above the band or nearly undamped spike between or
  beyond the data), and
- beyond ω_max, |K̂(jω)| does not rise again by more than :data:`RISE_PAST_BAND` of
  max|K(jω_data)| (:func:`rise_past_band`: no resonance past the band).

The first order is fitted from both SK starts (Levy, spread poles); each higher order from
the poles of the order below plus one (a warm start, so successive fits are nested), with a
Levy start added where the warm one does not improve on the order below or lands near the
tolerance. For diagonal couplings what is judged is the model after passivity enforcement:
a dense-grid version of the enforcement (:func:`cummins.identify.core.grid_passive_numerator`)
estimates its cost first, and the exact enforcement and test
(:func:`cummins.identify.enforce_siso.enforce_siso_passivity`) certify the orders that can be
accepted and the order finally picked. When enforcement with the poles kept costs more than
the tolerance, the best candidates are refitted with the poles free under passivity
(:func:`cummins.identify.core.refine_passive`, then certified exactly). The lowest
accepted order is returned. When none passes, the best *judged* order (lowest
relerrK among those that pass the guard and are stable) is returned and ``info`` says so;
if the best order within the strict guard is more than twice as inaccurate as one within
:data:`RELAXED_GUARD_FACTOR`, the latter is returned and ``info`` says so. The search also
stops early when relerrK has not improved by ``min_gain`` over ``patience``
successive usable orders (it is then a plateau, 8.3.3), and every judged order is on the curve.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import FitError, ModelError
from ..lti import den_roots, evaluate
from ..validate.metrics import fit_metrics
from .core import (
    GUARD_FACTOR,
    RationalFit,
    check_order,
    enforce_passive_numerator,
    fit_rational,
    grid_passive_numerator,
    passive_on_grid,
    peak_ratio,
    refine_passive,
    refit_numerator,
    stabilize,
)
from .options import DEFAULTS

__all__ = ["OrderChoice", "select_order", "judge_order", "causality_check", "RELAXED_GUARD_FACTOR",
           "CAUSALITY_FACTOR"]

#: When no order passes, the best order may peak up to this factor above max|K(jω_data)|
#: (a coarsely sampled resonance, FPSO roll: 1.2-2.6) if it is at least twice as accurate as
#: the best order within the strict guard; spurious poles peak at 10-10⁴ (measured on the shared
#: vessels).
RELAXED_GUARD_FACTOR = 3.0
#: An order whose dense-grid passivity estimate misses the tolerance by more than this factor is
#: rejected without the exact enforcement (the two agree to 3-4 digits on FPSO and semisub fits;
#: the slack covers the exact programme's fewer constraint points).
SCREEN_SLACK = 1.05
#: The second SK start is fitted when the first one's relerrK is within this factor of the
#: tolerance or of the best relerrK of the coupling so far.
SECOND_START_GATE = 1.5
#: How many of the best passive candidates of a coupling that meets no tolerance get their
#: poles refitted under passivity (:func:`cummins.identify.core.refine_passive`, 0.2-1 s each).
REFINE_PASSIVE = 2
#: ... when enforcement with the poles kept accounts for more than this share of its relerrK.
REFINE_SHARE = 0.2
#: A certified model whose relerrK exceeds its dense-grid estimate by more than this factor sends
#: the choice back to the rule (the estimate ranked it).
CERTIFY_SLACK = 1.05

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OrderChoice:
    """Result of :func:`select_order`.

    Attributes
    ----------
    fit
        The rational fit of the chosen order (stabilised).
    num, den
        Its stabilised numerator and denominator [SI].
    curve
        ``{"order", "relerrK", "R2A", "R2B", "peak_ratio", "stable", "accepted"}`` lists.
    info
        ``order_rule`` ("lowest accepted order", "best judged order: no order met ...", or
        "given"), ``iterations``, ``converged``.
    raw_model
        ``(num, den, order)`` of the most accurate stable fit within the peak guard the search
        met, before passivity enforcement (what model-based wild points are judged against);
        None when the order was given.
    """

    fit: RationalFit
    num: np.ndarray
    den: np.ndarray
    curve: dict[str, list[Any]] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    raw_model: tuple[np.ndarray, np.ndarray, int] | None = None


def judge_order(
    omega: np.ndarray,
    K: np.ndarray,
    added_mass: np.ndarray,
    damping: np.ndarray,
    added_mass_inf: float,
    n: int,
    *,
    weights: Any = DEFAULTS.weights,
    max_iter: int = DEFAULTS.max_iter,
    tolerance: float = DEFAULTS.tolerance,
    r2_min: float = DEFAULTS.r2_min,
    passive: bool = False,
    refine: bool = DEFAULTS.refine,
    budget: dict[str, Any] | None = None,
    avoid: Any = None,
    rise_guard: bool = True,
) -> tuple[RationalFit, np.ndarray, np.ndarray, dict[str, Any]]:
    """Fit one order, stabilise it, and judge it. Returns (fit, num, den, row of the curve).

    With ``passive`` (diagonal couplings), an order whose stable fit passes is then made
    passive (:func:`cummins.identify.enforce_siso.enforce_siso_passivity`, poles kept) and judged
    again: what is accepted is the model that leaves :func:`fit_radiation`, not a model that
    enforcement would later degrade. ``budget["alternatives"]`` (decremented) caps how many
    orders may try the alternative pole weightings (each costs two more enforcements).
    """
    J = _Judge(omega, K, added_mass, damping, added_mass_inf, n, weights=weights,
               max_iter=max_iter, tolerance=tolerance, r2_min=r2_min, passive=passive,
               refine=refine, avoid=avoid, rise_guard=rise_guard)
    prev = None if budget is None else budget.get("prev")
    if not refine and prev is not None and prev[0].size == n - 1:
        # Warm start from the poles of the order below plus one (the SK fits of successive
        # orders are then nested: FPSO 26 at n = 20 3.8 % against 5.2-7.0 % from the cold
        # starts); a cold start is added where the warm one did not improve on the order below
        # or lands near the tolerance, so a poor chain cannot persist.
        best = J.candidate(weights, _warm_start(prev[0], n, omega))
        cold = ["levy"] if (best["raw"] >= prev[1] or best["raw"] <= SECOND_START_GATE * tolerance
                            or not best["stable"] or best["pk"] > RELAXED_GUARD_FACTOR) else []
    else:
        best = J.candidate(weights, "levy")
        # SK's fixed point depends on its start (semisub 44 at n = 6: Levy 8.2 %, spread
        # poles 7.0 %; FPSO 26: 8.7 % vs 4.7 % at the chosen order)
        cold = [] if refine else ["poles"]
    for st in cold:
        if best["accepted"]:
            break
        c2 = J.candidate(weights, st)
        if _better(c2, best):
            best = c2
    if budget is not None and best["stable"]:
        _record(budget, best, n, K)
    if (
        passive
        and best["enforced"]
        and not best["accepted"]
        and best["m"]["relerrK"] <= 3 * tolerance
        and (budget is None or budget.get("alternatives", 0) > 0)
    ):
        if budget is not None:
            budget["alternatives"] -= 1
        best = _alternative_weights(J, best)
    return _judged_row(best, n)


@dataclass(frozen=True)
class _Judge:
    """One order of one coupling as :func:`judge_order` fits and judges it (its arguments)."""

    omega: np.ndarray
    K: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    added_mass_inf: float
    n: int
    weights: Any
    max_iter: int
    tolerance: float
    r2_min: float
    passive: bool
    refine: bool
    avoid: Any
    rise_guard: bool

    def candidate(self, pole_weights: Any, start: str | np.ndarray) -> dict[str, Any]:
        """The stable fit with poles located under ``pole_weights``, judged (and, with
        ``passive``, made passive and judged again)."""
        omega, K, n, weights = self.omega, self.K, self.n, self.weights
        if self.refine:
            rf_ = fit_rational(omega, K, n, weights=pole_weights, max_iter=self.max_iter,
                               start="both", refine=True)
        else:
            rf_ = fit_rational(omega, K, n, weights=pole_weights, max_iter=self.max_iter,
                               start=start)
        num_, den_, _ = stabilize(omega, K, rf_.num, rf_.den, weights=pole_weights)
        if pole_weights is not weights:
            # poles located with other weights, numerator for the user's objective
            num_ = refit_numerator(omega, K, den_, weights=weights)
        c: dict[str, Any] = _Candidate(
            {"rf": rf_, "num": num_, "num_raw": num_, "den": den_,
             "stable": bool(np.all(den_roots(den_).real < 0)), "enforced": False,
             "certified": not self.passive, "extra": {}})
        self.judge(c)
        c["raw"] = float(c["m"]["relerrK"])
        if self.passive and c["stable"] and c["accepted"]:
            self._make_passive(c)
        return c

    def _make_passive(self, c: dict[str, Any]) -> None:
        """The passive model of an accepted candidate ``c``, judged (``c`` updated)."""
        omega, K, weights, num_, den_ = self.omega, self.K, self.weights, c["num"], c["den"]
        prefer = None
        if not passive_on_grid(num_, den_, omega):
            # Screen first: the same programme on a dense grid costs a few ms where the
            # exact enforcement (one exact test per round) costs 50-100 ms, and predicts its
            # relerrK to 3-4 digits (FPSO 44, 55). Only an order it can accept goes on.
            num_g, changed = grid_passive_numerator(omega, K, num_, den_, weights=weights)
            if changed:
                trial = dict(c, num=num_g)
                self.judge(trial)
                if (not trial["accepted"]
                        and trial["m"]["relerrK"] > SCREEN_SLACK * self.tolerance):
                    c.update(num=num_g, m=trial["m"], pk=trial["pk"], accepted=False,
                             enforced=True)
                    c["extra"] = {"relerrK_before_enforcement": c["raw"],
                                  "enforcement_cost_relerrK": float(c["m"]["relerrK"])
                                  - c["raw"], "passivity_screen": "dense grid (estimate)"}
                    return
                if trial["accepted"]:
                    # cheap first: the screened numerator goes to the exact test as it is
                    # (one that misses the tolerance by less than the slack goes through
                    # the exact enforcement, whose fewer constraints may bring it within)
                    prefer = num_g
        num_p, extra_ = enforce_passive_numerator(omega, K, num_, den_, weights=weights,
                                                  prefer=prefer)
        c["certified"] = bool(extra_.get("passive_after", False))
        if extra_.get("passivity_enforced"):
            c["enforced"] = True
            c["num"] = num_p
            self.judge(c)
            c["accepted"] = c["accepted"] and c["certified"]
            extra_["relerrK_before_enforcement"] = c["raw"]
            extra_["enforcement_cost_relerrK"] = float(c["m"]["relerrK"]) - c["raw"]
        c["extra"] = extra_

    def judge(self, c: dict[str, Any]) -> None:
        """Metrics, peak ratio and acceptance of the model ``c["num"] / c["den"]`` (into ``c``)."""
        omega, K, avoid, num, den = self.omega, self.K, self.avoid, c["num"], c["den"]
        m_ = fit_metrics(omega, self.added_mass, self.damping, self.added_mass_inf,
                         evaluate(num, den, omega), K=K)

        def peak() -> float:
            pk_ = peak_ratio(num, den, K)
            if (avoid is not None and light_pole_at(den, avoid[0], avoid[1])) or (
                    beyond_band(num, den, float(np.max(omega)))):
                # a resonance where the data were dropped as bad is the model of the bad
                # point (IEA semi heave at 4.65 rad/s), and poles far beyond the band are not
                # determined by the data: outside even the relaxed guard
                pk_ = max(pk_, LIGHT_POLE_PENALTY)
            return pk_

        # the cheap criteria first: the peak guard (a dense-grid search) only for a model
        # they accept, or when the peak is read (the conjunction is the same either way)
        cheap = bool(c["stable"] and m_["R2A"] >= self.r2_min and m_["R2B"] >= self.r2_min
                     and m_["relerrK"] <= self.tolerance)
        c["m"] = m_
        if not cheap and isinstance(c, _Candidate):
            c.pop("pk", None)
            c.peak = peak
            c["accepted"] = False
            return
        c["pk"] = pk_ = peak()
        c["accepted"] = bool(
            cheap
            and pk_ <= GUARD_FACTOR
            and (not self.rise_guard
                 or rise_past_band(num, den, omega, K) <= RISE_PAST_BAND)
        )


class _Candidate(dict):
    """A candidate of :class:`_Judge` (a dict) whose peak ratio ``"pk"``, when its acceptance
    did not need it, is computed on first reading: a candidate that loses to another of its
    order is never asked. The value read is the one an eager judge would have stored (a
    function of the model alone)."""

    peak: Any = None

    def __missing__(self, key: str) -> Any:
        if key == "pk" and self.peak is not None:
            self["pk"] = pk = self.peak()
            return pk
        raise KeyError(key)


def _better(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return (a["accepted"], -a["m"]["relerrK"]) > (b["accepted"], -b["m"]["relerrK"])


def _record(budget: dict[str, Any], best: dict[str, Any], n: int, K: np.ndarray) -> None:
    """What the next orders of the search take from a stable judged order: its poles (warm
    start), the best relerrK within the relaxed guard, and the best raw model."""
    budget["prev"] = (np.asarray(best["rf"].poles), float(best["raw"]))
    if best["pk"] <= RELAXED_GUARD_FACTOR:
        budget["best_err"] = min(budget.get("best_err", np.inf), float(best["m"]["relerrK"]))
    # the unconstrained stable fit, for the model-based wild-point test (not passivity's
    # business: a point is wild when no good fit of the data goes near it)
    prev = budget.get("raw_model")
    pk_raw = best["pk"] if not best["enforced"] else peak_ratio(best["num_raw"], best["den"], K)
    if pk_raw <= GUARD_FACTOR and (prev is None or best["raw"] < prev[2]):
        budget["raw_model"] = (best["num_raw"], best["den"], best["raw"], n)


def _alternative_weights(J: _Judge, best: dict[str, Any]) -> dict[str, Any]:
    """The better of ``best`` and the candidates with poles located under 1/ω² and 1/ω."""
    # Enforcement with the poles kept can cost more than the tolerance; poles located with
    # the weighting of (46) (1/ω², more weight where B is small and violations start) or
    # 1/ω often admit a passive numerator that fits (semisub 44 at n = 12: 1.7 % -> 0.7 %).
    w = np.asarray(J.omega, dtype=float)
    base = np.ones(w.size) if J.weights is None else np.asarray(J.weights, dtype=float)
    for alt in (base / w**2, base / w):
        try:
            c = J.candidate(alt, "levy")
        except FitError:
            continue
        if _better(c, best):
            best = c
        if best["accepted"]:
            break
    return best


def _judged_row(
    best: dict[str, Any], n: int
) -> tuple[RationalFit, np.ndarray, np.ndarray, dict[str, Any]]:
    """(fit, num, den, row of the curve) of :func:`judge_order` from its best candidate."""
    rf, num, den, stable = best["rf"], best["num"], best["den"], best["stable"]
    if not best["certified"]:
        # a screened estimate is not a model that may leave fit_radiation: hand back the raw
        # stable fit, flagged, so that whoever uses it enforces passivity exactly
        num = best["num_raw"]
    m, pk, accepted, raw = best["m"], best["pk"], best["accepted"], best["raw"]
    enforced, extra = best["enforced"], best["extra"]
    row = {
        "order": int(n),
        "relerrK": float(m["relerrK"]),
        "R2A": float(m["R2A"]),
        "R2B": float(m["R2B"]),
        "peak_ratio": float(pk),
        "stable": stable,
        "accepted": accepted,
        "relerrK_unconstrained": raw,
        "enforced": enforced,
        "certified": bool(best["certified"]),
        "_extra": extra,
    }
    return rf, num, den, row


#: A pole is lightly damped when −Re p / |p| is below this (the radiation poles of the bundled
#: hulls have 0.04-0.2; the fits of the IEA semi's irregular frequencies 1e-5-1e-3).
LIGHT_POLE_ZETA = 0.01
#: The peak ratio a candidate with a lightly damped pole at a dropped frequency is judged at
#: (beyond RELAXED_GUARD_FACTOR: such a model is chosen only when nothing else is stable).
LIGHT_POLE_PENALTY = 1e3


def light_pole_at(den: Any, frequencies: Any, half_width: float) -> bool:
    """Whether Q = ``den`` has a lightly damped pole (:data:`LIGHT_POLE_ZETA`) whose
    frequency |Im p| is within ``half_width`` [rad/s] of one of ``frequencies``."""
    f = np.asarray(frequencies, dtype=float)
    if f.size == 0:
        return False
    p = den_roots(den)
    p = p[(p.imag > 0) & (-p.real < LIGHT_POLE_ZETA * np.abs(p))]
    return bool(p.size and np.any(np.abs(p.imag[:, None] - f[None, :]) <= half_width))


#: Every pole of a model is within this multiple of the band's ω_max. A pole at |p| = a ≫
#: ω_max adds r/(jω − p) ≈ −r/p (1 + jω/p) on the band: a nearly constant term whose
#: frequency dependence over the band is ω_max/a, so the data locate it only while that one
#: stands well above the misfit the tolerance allows (1 %): at 20 ω_max it is 5 %. Beyond,
#: the pole stands in for a feedthrough that relative degree one forbids (issue 19: roll of
#: the IEA semi had a real pole at 1.5e5 ω_max, and its .ss made HydroDyn's explicit
#: integration diverge). The radiation poles of the bundled hulls lie below 1.1 ω_max
#: (semisub, IEA semi), FPSO roll's at 18 ω_max (band cut at 3.2 rad/s by its irregular
#: frequencies).
POLE_BOUND = 20.0
#: Beyond ω_max, |K̂(jω)| must not rise again by more than this fraction of max|K(jω_data)|
#: (:func:`rise_past_band`): a resonance past the band that the data do not announce is not
#: in the data, and its damping inflates K̂(t) at small t. 5 % is a rise of the size of the
#: misfit a 1-5 % relerrK allows near the end of the band.
RISE_PAST_BAND = 0.05
_PAST_BAND = np.logspace(0.0, 2.0, 400)


def beyond_band(num: Any, den: Any, omega_max: float) -> bool:
    """Whether a model has a pole beyond :data:`POLE_BOUND` × ``omega_max``."""
    p = den_roots(den)
    return bool(p.size and float(np.abs(p).max()) > POLE_BOUND * omega_max)


def rise_past_band(num: Any, den: Any, omega: Any, K: Any) -> float:
    """How far |K̂(jω)| rises again beyond ω_max = max(``omega``), over ω_max … 100 ω_max, as
    a fraction of max|K(jω_data)| (0: it does not; see :data:`RISE_PAST_BAND`).

    The rise is measured above the running minimum of |K̂| from ω_max on. Where the data show
    the onset of a resonance at ω_max, the model may go on rising to its first maximum, the
    data's own trend, and what is measured is a rise after that maximum. Onset: over the last
    step |K| rises, or B = Re K, signed as its last value, rises (sign-free for couplings;
    semisub surge: |K| from 0.22 to 0.36 of max|K| and the model peaks at 0.59 at 1.2 ω_max;
    sway–roll: B from −0.095 to +0.073 while |K| falls).
    """
    w = np.asarray(omega, dtype=float)
    kc = np.asarray(K)
    o = np.argsort(w)
    w, kc = w[o], kc[o]
    k = np.abs(kc)
    if not k.size or not k.max() > 0:
        return 0.0
    a = np.abs(evaluate(num, den, w[-1] * _PAST_BAND))
    start = 0
    b = np.real(kc) * np.sign(np.real(kc[-1]))
    if k.size > 1 and (k[-1] > k[-2] or b[-1] > b[-2]):
        fall = np.flatnonzero(np.diff(a) < 0)
        start = int(fall[0]) if fall.size else a.size - 1
    a = a[start:]
    return float(np.max(a - np.minimum.accumulate(a)) / k.max())


def _warm_start(poles: np.ndarray, n: int, omega: np.ndarray) -> np.ndarray:
    """n starting poles [rad/s]: the n − 1 given ones plus one.

    Odd n: a real pole at the centre of the band is added. Even n: the real pole nearest the
    band centre becomes a lightly damped pair at its frequency (ζ ≈ 0.1), as in the starting
    poles of vector fitting.
    """
    p = np.asarray(poles, dtype=complex)
    wc = float(np.sqrt(np.min(omega) * np.max(omega)))
    is_real = np.abs(p.imag) <= 1e-9 * max(float(np.abs(p).max()), 1e-300)
    if n % 2 or not is_real.any():
        return np.concatenate([p, [complex(-wc, 0.0)]])[:n] if n % 2 else np.concatenate(
            [p[~is_real], [complex(-wc / 10, wc), complex(-wc / 10, -wc)]])[:n]
    real = p[is_real].real
    k = int(np.argmin(np.abs(np.log(np.abs(real) / wc))))
    a = abs(real[k])
    rest = np.delete(real, k).astype(complex)
    return np.concatenate([p[~is_real], rest, [complex(-a / 10, a), complex(-a / 10, -a)]])


def select_order(
    omega: np.ndarray,
    K: np.ndarray,
    added_mass: np.ndarray,
    damping: np.ndarray,
    added_mass_inf: float,
    *,
    order: Any = DEFAULTS.order,
    max_order: int = DEFAULTS.max_order,
    min_order: int = 2,
    tolerance: float = DEFAULTS.tolerance,
    r2_min: float = DEFAULTS.r2_min,
    weights: Any = DEFAULTS.weights,
    max_iter: int = DEFAULTS.max_iter,
    patience: int = 6,
    min_gain: float = 0.05,
    passive: bool = False,
    refine: bool = DEFAULTS.refine,
    avoid: Any = None,
) -> OrderChoice:
    """Choose the order of one coupling (see the module docstring for the rule).

    Parameters
    ----------
    omega, K, added_mass, damping
        Retained data [rad/s, SI].
    added_mass_inf
        A∞ [SI] (for Â, eq. (52)).
    order
        ``"auto"`` or an int (then that order is fitted, judged and returned).
    max_order, min_order
        Search range; orders the data cannot determine (2n − 1 ≥ 2N) are not tried.
    tolerance
        relerrK an accepted order must meet.
    r2_min
        R²(A) and R²(B) an accepted order must meet.
    patience, min_gain
        Stop after ``patience`` successive orders that lower the best relerrK by less than
        the fraction ``min_gain``.
    passive
        Judge the passive model (diagonal couplings; see :func:`judge_order`).
    refine
        Re-fit the chosen order from both starts with the variable-projection refinement of
        :func:`fit_rational` and keep it when it is better (too slow for every order tried).
    avoid
        ``(frequencies, half_width)`` [rad/s]: the dropped frequencies; a model with a
        lightly damped pole within ``half_width`` of one is judged outside the peak guard
        (:func:`light_pole_at`).

    Returns
    -------
    OrderChoice
    """
    common = dict(
        weights=weights, max_iter=max_iter, tolerance=tolerance, r2_min=r2_min, passive=passive,
        avoid=avoid,
    )
    data = (omega, K, added_mass, damping, added_mass_inf)
    curve: dict[str, list[Any]] = {k: [] for k in _CURVE_KEYS}
    if not isinstance(order, str):
        return _given_choice(data, order, min_order, refine, common)
    if order != "auto":
        raise FitError(
            f"order must be 'auto', an int or a dict of ints per coupling, got {order!r}"
        )
    npts = np.asarray(omega).size
    top = min(int(max_order), npts)  # 2n − 1 < 2N
    if top < min_order:
        raise FitError(
            f"only {npts} frequencies: not enough to determine even order {min_order}; "
            "supply more data"
        )
    common["budget"] = {"alternatives": 3}
    cands, first_ok = _search(data, int(min_order), top, patience, min_gain, common, curve)
    if first_ok is not None:
        chosen = first_ok
        rule = "lowest accepted order"
    else:
        chosen, rule = _best_judged(data, cands, curve, common)
    rf, num, den, extra = chosen["rf"], chosen["num"], chosen["den"], chosen["extra"]
    if refine:
        n = rf.order
        i = curve["order"].index(n)
        row = {k: curve[k][i] for k in curve}
        row["_extra"] = extra
        rf2, num2, den2, row2 = _refined(omega, K, added_mass, damping, added_mass_inf, n, common,
                                         (rf, num, den, row))
        if rf2 is not rf:
            rf, num, den, extra = rf2, num2, den2, row2["_extra"]
            rule += "; refined (variable projection)"
            curve.setdefault("refined_relerrK", [None] * len(curve["order"]))
            curve["refined_relerrK"][i] = row2["relerrK"]
    info = {"order_rule": rule, "iterations": rf.iterations, "converged": rf.converged}
    info.update(extra)
    raw = common["budget"].get("raw_model")
    return OrderChoice(rf, num, den, curve, info,
                       raw_model=None if raw is None else (raw[0], raw[1], raw[3]))


def _given_choice(data: tuple[Any, ...], order: Any, min_order: int, refine: bool,
                  common: dict[str, Any]) -> OrderChoice:
    """:func:`select_order` for a given order."""
    omega, K, added_mass, damping, added_mass_inf = data
    n = check_order(order, np.asarray(omega).size)
    if refine:
        rf, num, den, row = judge_order(omega, K, added_mass, damping, added_mass_inf, n,
                                        **common)
        rf, num, den, row = _refined(omega, K, added_mass, damping, added_mass_inf, n, common,
                                     (rf, num, den, row))
    else:
        rf, num, den, row = _given_order(omega, K, added_mass, damping, added_mass_inf, n,
                                         int(min_order), common)
    info = {"order_rule": "given", "iterations": rf.iterations, "converged": rf.converged}
    info.update(row.pop("_extra"))
    return OrderChoice(rf, num, den, {}, info)


def _search(
    data: tuple[Any, ...], min_order: int, top: int, patience: int, min_gain: float,
    common: dict[str, Any], curve: dict[str, list[Any]],
) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    """Judge the orders from ``min_order`` up (into ``curve``): (candidates, first accepted).

    The search stops at the first accepted order, at ``top``, or after ``patience`` orders
    that lower the best relerrK (within the relaxed guard) by less than ``min_gain``.
    """
    omega, K, added_mass, damping, added_mass_inf = data
    cands: list[dict[str, Any]] = []
    first_ok = None
    best_err: float | None = None
    since = 0
    for n in range(min_order, top + 1):
        rf, num, den, row = judge_order(omega, K, added_mass, damping, added_mass_inf, n, **common)
        for k in curve:
            curve[k].append(row[k])
        log.debug("order %d: %s", n, row)
        cand = {"n": n, "rf": rf, "num": num, "den": den, "extra": row["_extra"],
                "err": row["relerrK"], "pk": row["peak_ratio"], "stable": row["stable"],
                "enforced": row["enforced"] and row["certified"],
                "certified": row["certified"], "raw": row["relerrK_unconstrained"],
                "screened": row["enforced"] and not row["certified"]}
        cands.append(cand)
        if row["accepted"]:
            first_ok = cand
            break
        if row["stable"] and row["peak_ratio"] <= RELAXED_GUARD_FACTOR:
            if best_err is None or row["relerrK"] < best_err * (1 - min_gain):
                since = 0
            else:
                since += 1
            if best_err is None or row["relerrK"] < best_err:
                best_err = row["relerrK"]
        if since >= patience:
            log.debug("order search stopped at %d: no gain over %d orders", n, patience)
            break
    return cands, first_ok


def _best_judged(data: tuple[Any, ...], cands: list[dict[str, Any]], curve: dict[str, list[Any]],
                 common: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """(candidate, rule) when no order was accepted: the rule of :func:`_pick`, on the passive
    models for a diagonal coupling (each pick certified exactly, repeated if that fails)."""
    omega, K, added_mass, damping, added_mass_inf = data
    passive, weights = common["passive"], common["weights"]
    strict = [c for c in cands if c["stable"] and c["pk"] <= GUARD_FACTOR]
    relaxed = [c for c in cands if c["stable"] and c["pk"] <= RELAXED_GUARD_FACTOR]
    screen = lambda c: _screen_passive(  # noqa: E731
        c, omega, K, added_mass, damping, added_mass_inf, weights)
    if passive:
        _passive_pool(data, strict, relaxed, screen, common)
    # the last resort: every stable candidate, whatever its peak (a model that says what
    # it misses is more use than no model for the whole vessel)
    usable = [c for c in cands if c["stable"]]
    while True:
        if passive and weights is None:
            _screen_lowest(strict, 1, screen)
            _screen_lowest(relaxed, 1, screen)
        chosen, rule = _pick(strict, relaxed, curve, common["tolerance"], common["r2_min"],
                             usable)
        if not passive or chosen["certified"]:
            break
        est = chosen["err"]
        _make_passive(chosen, omega, K, added_mass, damping, added_mass_inf, weights)
        if not chosen["certified"]:
            strict = [c for c in strict if c is not chosen]
            relaxed = [c for c in relaxed if c is not chosen]
            usable = [c for c in usable if c is not chosen]
        elif chosen["err"] <= CERTIFY_SLACK * est:
            break
    if chosen["enforced"]:
        i = curve["order"].index(chosen["n"])
        curve["relerrK"][i] = chosen["err"]
        curve["enforced"][i] = True
    return chosen, rule


def _passive_pool(data: tuple[Any, ...], strict: list[dict[str, Any]],
                  relaxed: list[dict[str, Any]], screen: Any, common: dict[str, Any]) -> None:
    """Estimate the passive relerrK of the candidates that can be picked, and add the passive
    refits with free poles of the best few (``strict`` and ``relaxed`` extended in place)."""
    omega, K, added_mass, damping, added_mass_inf = data
    weights, tolerance, avoid = common["weights"], common["tolerance"], common["avoid"]
    # What leaves fit_radiation is the passive model: judge after enforcement, not
    # before (FPSO 44: 1.3 % raw became 3.5 % once passive). The dense-grid screen
    # estimates every usable order's passive relerrK (to 3-4 digits); the exact
    # enforcement then certifies the order the rule picks, and the pick is repeated
    # if certification fails or costs more than the estimate.
    if weights is None:
        # Cheap checks first: only the candidates that can rank among the best few are
        # screened (the rest cannot be picked: their unconstrained relerrK, a lower
        # bound of the passive one, is already worse)
        _screen_lowest(strict, 2, screen)
        _screen_lowest(relaxed, 2, screen)
    else:
        for c in relaxed:
            screen(c)
    # Enforcement with the poles kept can cost several times the fit's error (FPSO 44:
    # 1.2 % -> 4.7 %); for the best few, let the poles move too (refine_passive). The
    # passive refit cannot do much better than the unconstrained fit: the candidates
    # are the best two of each guard by estimate, taken by unconstrained relerrK.
    best_few = sorted(strict, key=lambda c: c["err"])[:2] + sorted(
        relaxed, key=lambda c: c["err"])[:2]
    cands_r = sorted({id(d): d for d in best_few}.values(), key=lambda d: d["raw"])
    # (only where enforcement is a real part of the error: barge heave loses 0.05 % of
    # 2.3 % to it, and moving its poles cannot help)
    for c in [d for d in cands_r if d["err"] > tolerance
              and d["err"] - d["raw"] > REFINE_SHARE * d["err"]][:REFINE_PASSIVE]:
        r = _refined_passive(c, omega, K, added_mass, damping, added_mass_inf, weights)
        if r is not None and ((avoid is not None and light_pole_at(r["den"], *avoid))
                              or beyond_band(r["num"], r["den"], float(np.max(omega)))):
            r = None  # its poles moved onto a dropped (bad) frequency or off the band
        if r is not None and r["pk"] <= RELAXED_GUARD_FACTOR:
            relaxed.append(r)
            if r["pk"] <= GUARD_FACTOR:
                strict.append(r)
    log.debug("passive candidates (order, relerrK, peak ratio, certified): %s",
              [(c["n"], round(c["err"], 5), round(c["pk"], 3), c["certified"])
               for c in sorted(relaxed, key=lambda c: c["err"])])


#: The data are called not causal when right-half-plane poles let the free-pole fit remove
#: more than half of the stable fit's squared misfit (cost ratio above √2): most of what the
#: stable model misses is then an anti-causal part. A diagnostic only: nothing is dropped or
#: refitted because of it. Barge heave: ratio ~10 (0.2 % against 2.4 %), roll ~2; on consistent
#: data the two fits coincide (semisub: no coupling even reaches the check).
CAUSALITY_FACTOR = float(np.sqrt(2.0))


def causality_check(omega: np.ndarray, K: np.ndarray, order: int, stable_cost: float,
                    *, weights: Any = None, max_iter: int = 20) -> dict[str, Any]:
    """Is a coupling that misses its tolerance limited by its data rather than by the fit?

    A causal (stable) K̂ cannot represent an anti-causal part of the data: on the whole axis
    the stable and antistable rational functions are orthogonal in L², so the best stable fit
    misses the data by about the size of that part. The test fits the same order with the
    poles left free: if that fit needs poles in the right half-plane inside the band and is
    :data:`CAUSALITY_FACTOR` times better than ``stable_cost`` (the stable fit's cost on the
    same points; i.e. it removes more than half of the squared misfit), the data are not
    consistent with a causal model with this A∞ there (BEM mesh or irregular-frequency
    errors, or a wrong A∞), and no order will fix it.

    Returns ``{"order", "cost_free_poles", "cost_stable", "anticausal_share" (1 − (free /
    stable)²: the share of the stable fit's squared misfit the free poles remove),
    "unstable_poles" ([[re, im], ...], upper half-plane, rad/s), "consistent"}``.
    """
    w = np.asarray(omega, dtype=float)
    try:
        free = fit_rational(w, K, int(order), weights=weights, max_iter=max_iter, stable=False,
                            start="both")
    except FitError as exc:
        return {"order": int(order), "error": str(exc), "consistent": None}
    p = free.poles
    rhp = p[(p.real > 0) & (p.imag >= 0) & (np.abs(p) >= w.min()) & (np.abs(p) <= w.max())]
    consistent = not (rhp.size and free.cost * CAUSALITY_FACTOR < stable_cost)
    return {
        "order": int(order),
        "cost_free_poles": float(free.cost),
        "cost_stable": float(stable_cost),
        "anticausal_share": float(1.0 - (free.cost / stable_cost) ** 2) if stable_cost > 0 else 0.0,
        "unstable_poles": [[float(z.real), float(z.imag)] for z in rhp],
        "consistent": bool(consistent),
    }


def _given_order(omega, K, added_mass, damping, added_mass_inf, n, min_order, common):
    """Order n fitted as the automatic search fits it, so that a saved order repeats the run.

    The warm-start chain runs from ``min_order`` up to n (the fit of order n depends on the
    fits below it); for a diagonal coupling the order-n model then goes through the same
    passive steps as a best-judged order (screen, refit with free poles when enforcement
    with the poles kept costs more than the tolerance, exact certification).
    """
    opts = dict(common)
    opts["budget"] = {"alternatives": 3}
    out = None
    for m in range(min(min_order, n), n + 1):
        out = judge_order(omega, K, added_mass, damping, added_mass_inf, m, **opts)
    rf, num, den, row = out
    if not common.get("passive") or row["accepted"] or row["certified"] or not row["stable"]:
        return rf, num, den, row
    tol = common["tolerance"]
    c = {"n": n, "rf": rf, "num": num, "den": den, "extra": row["_extra"], "err": row["relerrK"],
         "pk": row["peak_ratio"], "stable": True, "enforced": False, "certified": False,
         "raw": row["relerrK_unconstrained"], "screened": row["enforced"]}
    _screen_passive(c, omega, K, added_mass, damping, added_mass_inf, common["weights"])
    if c["err"] > tol and c["err"] - c["raw"] > REFINE_SHARE * c["err"]:
        r = _refined_passive(c, omega, K, added_mass, damping, added_mass_inf, common["weights"])
        if r is not None and not ((common.get("avoid") is not None
                                   and light_pole_at(r["den"], *common["avoid"]))
                                  or beyond_band(r["num"], r["den"], float(np.max(omega)))):
            c = r
    if not c["certified"]:
        _make_passive(c, omega, K, added_mass, damping, added_mass_inf, common["weights"])
    if c["certified"]:
        row = dict(row, relerrK=c["err"], peak_ratio=c["pk"], enforced=c["enforced"],
                   certified=True, _extra=c["extra"])
        return rf, c["num"], c["den"], row
    return rf, num, den, row


def _pick(strict, relaxed, curve, tolerance, r2_min, usable=()):
    """The rule of the module docstring when no order is accepted: (candidate, rule text).

    When no candidate is within the relaxed guard, the most accurate of ``usable`` (stable;
    for a diagonal coupling the caller certifies it passive) is returned, with a rule that
    says the guard was not met; only when there is none at all is this a FitError."""
    bs = min(strict, key=lambda c: (c["err"], c["n"])) if strict else None
    br = min(relaxed, key=lambda c: (c["err"], c["n"])) if relaxed else None
    if bs is not None and (br is None or bs["err"] <= 2 * br["err"]):
        return bs, (
            f"best judged order: no order up to {curve['order'][-1]} met relerrK <= "
            f"{tolerance}, R2A and R2B >= {r2_min} and the peak guard"
        )
    if br is not None:
        return br, (
            f"best judged order with the peak guard relaxed to {RELAXED_GUARD_FACTOR} max|K|: "
            f"no order up to {curve['order'][-1]} met relerrK <= {tolerance}, R2A and R2B >= "
            f"{r2_min} and max|K̂| <= {GUARD_FACTOR} max|K| (a sharp resonance sampled "
            "coarsely peaks between the data points)"
        )
    if usable:
        bu = min(usable, key=lambda c: (c["pk"], c["err"], c["n"]))
        return bu, (
            f"best stable order, peak guard not met: no order up to {curve['order'][-1]} was "
            f"within max|K̂| <= {RELAXED_GUARD_FACTOR} max|K| (this one peaks at "
            f"{bu['pk']:.3g} max|K|)"
        )
    raise FitError(
        "no judged order was stable, within the peak guard "
        f"(max|K̂| <= {RELAXED_GUARD_FACTOR} max|K|) and (for a diagonal coupling) certified "
        f"passive; orders tried {curve['order']}"
    )


def _make_passive(c, omega, K, added_mass, damping, added_mass_inf, weights) -> None:
    """Enforce passivity on candidate ``c`` in place (new num, err, extra)."""
    if c["enforced"] and c["certified"]:
        return
    try:
        num_p, extra = enforce_passive_numerator(omega, K, c["num"], c["den"], weights=weights,
                                                 prefer=c.get("num_grid"))
    except (FitError, np.linalg.LinAlgError):
        return
    c["certified"] = bool(extra.get("passive_after", False))
    if not extra.get("passivity_enforced"):
        c["extra"] = extra
        return
    m = fit_metrics(
        omega, added_mass, damping, added_mass_inf, evaluate(num_p, c["den"], omega), K=K
    )
    extra["relerrK_before_enforcement"] = c["raw"]
    extra["enforcement_cost_relerrK"] = float(m["relerrK"]) - c["raw"]
    c.update(num=num_p, err=float(m["relerrK"]), extra=extra, enforced=True,
             pk=max(c["pk"], peak_ratio(num_p, c["den"], K)))


def _refined_passive(c, omega, K, added_mass, damping, added_mass_inf, weights):
    """Candidate ``c`` with poles and residues refitted under passivity, certified, or None."""
    try:
        out = refine_passive(omega, K, c["num_raw"] if "num_raw" in c else c["num"], c["den"],
                             weights=weights)
        if out is None:
            return None
        num_r, den_r = out
        if not np.all(np.roots(den_r).real < 0):
            return None
        num_p, extra = enforce_passive_numerator(omega, K, num_r, den_r, weights=weights)
    except (FitError, ModelError, np.linalg.LinAlgError):
        return None
    if not extra.get("passive_after") or not np.all(np.roots(den_r).real < 0):
        return None
    m = fit_metrics(omega, added_mass, damping, added_mass_inf, evaluate(num_p, den_r, omega), K=K)
    if not m["relerrK"] < c["err"]:
        return None
    extra["relerrK_before_enforcement"] = c["raw"]
    extra["enforcement_cost_relerrK"] = float(m["relerrK"]) - c["raw"]
    extra["passivity_poles_refitted"] = True
    extra["relerrK_passive_poles_kept"] = c["err"]
    return dict(c, num=num_p, den=den_r, err=float(m["relerrK"]), extra=extra, enforced=True,
                certified=True, pk=peak_ratio(num_p, den_r, K), num_grid=None)


def _estimated(c: dict[str, Any]) -> bool:
    """Whether candidate ``c``'s ``err`` is its passive relerrK (certified or estimated)."""
    return bool(c["certified"] or c["enforced"] or c.get("screened") or c.get("screen_done"))


def _screen_lowest(group: list[dict[str, Any]], k: int, screen: Any) -> None:
    """Screen candidates of ``group`` (in place) until its ``k`` lowest passive relerrK are
    known: in the order of their unconstrained relerrK ``raw``, which bounds the passive one
    from below (the passive residues minimise the same unweighted misfit under constraints),
    stopping once k known values lie below every remaining bound. The k lowest are then the
    same as if every candidate had been screened."""
    while True:
        todo = [c for c in group if not _estimated(c)]
        if not todo:
            return
        nxt = min(todo, key=lambda c: (c["raw"], c["n"]))
        known = sorted(c["err"] for c in group if _estimated(c))
        if len(known) >= k and known[k - 1] < nxt["raw"] * (1.0 - 1e-9):
            return
        screen(nxt)
        nxt["screen_done"] = True


def _screen_passive(c, omega, K, added_mass, damping, added_mass_inf, weights) -> None:
    """Dense-grid estimate of candidate ``c`` once passive: ``err`` and ``pk`` (not certified)."""
    if c["certified"] or c["enforced"] or c.get("screened"):
        return
    c["screen_done"] = True
    try:
        num_g, changed = grid_passive_numerator(omega, K, c["num"], c["den"], weights=weights)
    except (FitError, np.linalg.LinAlgError):
        return
    if changed:
        m = fit_metrics(omega, added_mass, damping, added_mass_inf,
                        evaluate(num_g, c["den"], omega), K=K)
        c["err"] = float(m["relerrK"])
        c["num_grid"] = num_g  # the exact certification tries this one first


def _refined(omega, K, added_mass, damping, added_mass_inf, n, common, current):
    """The refined fit of order n if it is no worse on every criterion, else ``current``."""
    rf, num, den, row = current
    opts = dict(common)
    try:
        rf2, num2, den2, row2 = judge_order(
            omega, K, added_mass, damping, added_mass_inf, n, refine=True, **opts
        )
    except (FitError, np.linalg.LinAlgError) as exc:
        log.debug("refinement of order %d failed (%s): the SK fit is kept", n, exc)
        return current
    ok_guard = row2["stable"] and (row2["peak_ratio"] <= max(GUARD_FACTOR, row["peak_ratio"]))
    if ok_guard and row2["relerrK"] < row["relerrK"] and (row2["accepted"] or not row["accepted"]):
        return rf2, num2, den2, row2
    return current


_CURVE_KEYS = (
    "order", "relerrK", "R2A", "R2B", "peak_ratio", "stable", "accepted",
    "relerrK_unconstrained", "enforced",
)
