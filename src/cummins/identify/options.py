"""FitOptions: the options of a fit, defined once (values, defaults, checks, what they mean).

:func:`cummins.fit_radiation`, :func:`cummins.fit_coupling` and
:func:`cummins.fit_coupling_joint` take these options as keyword arguments or as one
``options=FitOptions(...)``; run configurations (:mod:`cummins.config`) and the command line
build one. Every value is checked when the object is made, so a bad option is a
:class:`cummins.FitError` naming it before any data are touched; what depends on the data (an
order the frequencies cannot determine, a band or a wild point outside them) is checked by the
fit.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import FitError

__all__ = [
    "FitOptions",
    "DEFAULTS",
    "PASSIVITY_MODES",
    "AINF_MODES",
    "MAX_ITER",
    "JOINT_MAX_ITER",
    "enforces_diagonal",
    "NEGLIGIBLE_COUPLING",
    "SPREAD_TOLERANCE",
    "BAND_CUTS",
]

#: What ``passivity`` may be (see :class:`FitOptions`).
PASSIVITY_MODES = ("diagonal", "check", "mimo")
#: What ``ainf`` may be (see :class:`FitOptions`).
AINF_MODES = ("auto", "data", "estimate")
#: Cap on the SK iterations per rational fit (``max_iter``) of every fit made through
#: :func:`cummins.fit_radiation`, :func:`cummins.fit_coupling` or a FitOptions.
MAX_ITER = 20
#: ``max_iter`` of :func:`cummins.fit_coupling_joint` when it is called on its own, with
#: neither ``max_iter`` nor ``options``: 30, as that function always had. Through
#: :func:`cummins.fit_coupling`, :func:`cummins.fit_radiation` or ``options`` the joint fit
#: takes ``FitOptions.max_iter`` (20 by default).
JOINT_MAX_ITER = 30
#: A coupling whose kernel never exceeds this fraction of sqrt(max|K_ii| max|K_jj|) (K of
#: eq. (10), each DOF's own scale) is numerical noise around a coupling that symmetry makes
#: zero, not a fluid-memory effect to model: the three-fold symmetric IEA 15 MW semi has
#: heave–pitch, roll–yaw, surge–heave and sway–yaw at 1.3e-3 to 4.4e-3 (fitted at 30-450 %
#: error with out-of-band peaks when kept), two Capytaine cylinders meshed without symmetry
#: 2e-6 to 2e-5; the weakest genuine couplings of the bundled data are 0.037 (two cylinders),
#: 0.061 (FPSO surge–heave) and up. 1e-2 lies between the two by a factor of 2-4 each way.
NEGLIGIBLE_COUPLING = 1e-2
#: A∞ is called well determined when its estimates over the variants of
#: :func:`cummins.identify.joint.ainf_sensitivity` lie within this fraction of |Â∞| of each
#: other. 2 %: the FPSO heave and pitch estimates, which are known to be good (measured: within
#: ±0.25 % at every order ≥ 4), move by < 0.5 %; its heave–pitch coupling, which is not (±10 %
#: with order), moves by more.
#: Measured on the shared data (FPSO, semisub, barge, two cylinders; A∞ hidden): the 30 couplings
#: called well determined were within 3 % of the BEM's A∞ (20 of them within 1 %); the flagged
#: ones were off by up to several hundred percent (small off-diagonal terms). The spread alone is
#: not a bound: an estimate that is stable over orders and band limits can still be biased by
#: the part of B beyond the band (barge sway −1.9 %, spread 0.7 %), so the tail sensitivity
#: (:func:`cummins.identify.joint.tail_sensitivity`) must meet the same tolerance.
SPREAD_TOLERANCE = 0.02
#: Fractions by which the upper band limit is lowered to probe the sensitivity of the estimate
#: ("the top 20–30 % of the band": the FPSO's 2.0 … 3.0 rad/s check is a 33 % cut).
BAND_CUTS = (0.1, 0.2, 0.3)


def enforces_diagonal(passivity: str) -> bool:
    """The one rule for what ``passivity`` asks of a diagonal coupling: made passive (its order
    judged on the passive model, the model returned passive) for ``"diagonal"`` and
    ``"mimo"``; passivity only decided for ``"check"``."""
    return passivity != "check"


@dataclass(frozen=True)
class FitOptions:
    """Every option of a radiation fit (:func:`cummins.fit_radiation`; one coupling:
    :func:`cummins.fit_coupling`, :func:`cummins.fit_coupling_joint`).

    The defaults are those of :func:`cummins.fit_radiation`; the meaning of each field is
    documented there. Which pairs to fit (``couplings``) and on how many processes
    (``workers``) are not options of the model and stay arguments of the call. Frozen: a
    changed copy is ``dataclasses.replace(options, tolerance=0.02)``. A dict or list given as a
    value is kept as given (not copied).

    Two defaults differ by function, each for its reason, and nowhere else:
    ``passivity`` is ``"mimo"`` for :func:`cummins.fit_radiation` and ``"diagonal"`` for the
    one-coupling functions (a single coupling has no MIMO step; per coupling the two mean the
    same, :func:`enforces_diagonal`), and :func:`cummins.fit_coupling_joint` called on its own
    caps the SK iterations at :data:`JOINT_MAX_ITER` (30) instead of ``max_iter``.

    ``spread_tolerance`` and ``band_cuts`` (the A∞ sensitivity of section 9,
    :func:`cummins.identify.joint.ainf_sensitivity`) are used only where A∞ is estimated and
    change what ``info`` says about the estimate, not the model. ``refine`` and
    ``keep_points`` are used only where A∞ is known.

    Examples
    --------
    >>> from cummins import FitOptions
    >>> opts = FitOptions(order=6, passivity="check")
    >>> opts.enforce_diagonal, opts.mimo, opts.check_only
    (False, False, True)
    >>> FitOptions(tolerance=-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    cummins.errors.FitError: tolerance must be a number >= 0 (...), got -1
    """

    order: Any = "auto"
    band: Any = None
    ainf: str = "auto"
    tolerance: float = 0.01
    r2_min: float = 0.99
    max_order: int = 20
    wild_points: Any = "auto"
    passivity: str = "mimo"
    weights: Any = None
    symmetric: bool | None = None
    max_iter: int = MAX_ITER
    refine: bool = False
    negligible: float = NEGLIGIBLE_COUPLING
    keep_points: Any = None
    spread_tolerance: float = SPREAD_TOLERANCE
    band_cuts: Any = BAND_CUTS

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _CHECKS[f.name](getattr(self, f.name))

    # -- what passivity means (the one rule, :func:`enforces_diagonal`)
    @property
    def enforce_diagonal(self) -> bool:
        """Each diagonal coupling is made passive (``"diagonal"`` and ``"mimo"``)."""
        return enforces_diagonal(self.passivity)

    @property
    def mimo(self) -> bool:
        """The whole K̂(s) is then made passive (:func:`cummins.identify.apply_mimo_passivity`)."""
        return self.passivity == "mimo"

    @property
    def check_only(self) -> bool:
        """Passivity is decided, never enforced."""
        return not self.enforce_diagonal

    @classmethod
    def split(cls, kwargs: Mapping[str, Any]) -> tuple[FitOptions, dict[str, Any]]:
        """(the FitOptions of the option names in ``kwargs``, the other entries): keyword
        arguments of :func:`cummins.fit_radiation` as a run configuration or the command line
        gathers them, into ``options`` and the arguments of the call (``couplings``,
        ``workers``)."""
        names = {f.name for f in dataclasses.fields(cls)}
        return (cls(**{k: v for k, v in kwargs.items() if k in names}),
                {k: v for k, v in kwargs.items() if k not in names})

    @classmethod
    def of_call(cls, options: FitOptions | None, func: Callable[..., Any],
                given: Mapping[str, Any]) -> FitOptions:
        """The options of a call of ``func`` whose arguments are ``given`` (its ``locals()``).

        Without ``options``: the FitOptions of the keyword arguments (a field ``func`` does not
        take gets the FitOptions default). With ``options``: those, and a FitError for any
        keyword set to a value other than both its default and the options' value (a keyword
        left at its default defers to ``options``).
        """
        params = inspect.signature(func).parameters
        names = [f.name for f in dataclasses.fields(cls) if f.name in params]
        if options is None:
            return cls(**{k: given[k] for k in names})
        if not isinstance(options, FitOptions):
            raise FitError(f"options must be a cummins.FitOptions, got {type(options).__name__}; "
                           "build one with FitOptions(**mapping)")
        clash = [k for k in names if not _same(given[k], params[k].default)
                 and not _same(given[k], getattr(options, k))]
        if clash:
            both = ", ".join(f"{k}={given[k]!r} (options.{k}={getattr(options, k)!r})"
                             for k in clash)
            raise FitError(
                f"{func.__name__}: {both} given both as keyword and in options; give each option "
                f"in one place, e.g. options=dataclasses.replace(options, {clash[0]}=...)")
        return options


def _same(a: Any, b: Any) -> bool:
    """Whether two option values are the same (arrays element by element)."""
    if a is b:
        return True
    try:
        return bool(a == b)
    except (TypeError, ValueError):  # numpy arrays
        try:
            return bool(np.array_equal(np.asarray(a), np.asarray(b)))
        except (TypeError, ValueError):
            return False


# ----------------------------------------------------------------------------- checks


def _real(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(
        x, (bool, np.bool_)) and math.isfinite(float(x))


def _integer(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def _is_pair(k: Any) -> bool:
    return isinstance(k, tuple) and len(k) == 2


def _or_per_coupling(name: str, check: Callable[[Any], None]) -> Callable[[Any], None]:
    """``check`` of one value, or of every entry of a per-coupling dict
    ``{(influenced, radiating): value}``."""
    def each(value: Any) -> None:
        if not isinstance(value, Mapping):
            check(value)
            return
        bad = [k for k in value if not _is_pair(k)]
        if bad:
            raise FitError(f"{name}: the keys of a per-coupling dict are (influenced, radiating) "
                           f"pairs of DOF names, e.g. {{('Heave', 'Heave'): ...}}, got {bad[0]!r}")
        for k, v in value.items():
            if isinstance(v, Mapping):
                raise FitError(f"{name}: the entry for coupling {k} is itself a dict; give one "
                               "value per coupling")
            check(v)
    return each


def _check_order(order: Any) -> None:
    from .core import check_order

    if isinstance(order, str):
        if order != "auto":
            raise FitError(
                f"order must be 'auto', an int or a dict of ints per coupling, got {order!r}")
    else:
        check_order(order, 2**62)  # the data's own limit is checked by the fit


def _check_band(band: Any) -> None:
    from .prepare import band_of

    if band is not None:
        band_of(band, ("", ""))


def _check_ainf(ainf: Any) -> None:
    if not (isinstance(ainf, str) and ainf in AINF_MODES):
        raise FitError(f"ainf must be one of {AINF_MODES}, got {ainf!r}")


def _check_passivity(passivity: Any) -> None:
    if not (isinstance(passivity, str) and passivity in PASSIVITY_MODES):
        raise FitError(f"passivity must be one of {PASSIVITY_MODES}, got {passivity!r}")


def _number(name: str, what: str, ok: Callable[[float], bool]) -> Callable[[Any], None]:
    def check(x: Any) -> None:
        if not (_real(x) and ok(float(x))):
            raise FitError(f"{name} must be {what}, got {x!r}")
    return check


def _integer_at_least(name: str, low: int, why: str) -> Callable[[Any], None]:
    def check(x: Any) -> None:
        if not _integer(x):
            raise FitError(f"{name} must be an integer >= {low} ({why}), got {x!r}")
        if x < low:
            raise FitError(f"{name} must be >= {low}, got {x} ({why})")
    return check


def _frequencies(name: str, points: Any) -> None:
    """A list of frequencies [rad/s] (a FitError naming ``name`` otherwise)."""
    try:
        ok = not isinstance(points, str) and all(_real(p) for p in points)
    except TypeError:  # not iterable
        ok = False
    if not ok:
        raise FitError(f"{name} must be a list of frequencies in rad/s (or a dict of them per "
                       f"coupling), got {points!r}")


def _check_wild_points(wp: Any) -> None:
    if isinstance(wp, str):
        if wp not in ("auto", "none"):
            raise FitError(
                f"wild_points must be 'auto', 'none' or a list of frequencies, got {wp!r}")
    else:
        _frequencies("wild_points", wp)


def _check_keep_points(kp: Any) -> None:
    if kp is not None:
        _frequencies("keep_points", kp)


def _check_weights(w: Any) -> None:
    if isinstance(w, str):
        if w not in ("uniform", "paper"):
            raise FitError(
                f"weights must be None, 'uniform', 'paper', a callable or a dict, got {w!r}")
    elif w is not None and not callable(w):
        raise FitError(
            "weights must be None, 'uniform', 'paper', a callable of omega [rad/s] or a dict of "
            f"them per coupling, got {type(w).__name__}")


def _flag(name: str, none: bool = False) -> Callable[[Any], None]:
    def check(x: Any) -> None:
        if not (isinstance(x, (bool, np.bool_)) or (none and x is None)):
            also = " or None (decided from the data)" if none else ""
            raise FitError(f"{name} must be True or False{also}, got {x!r}")
    return check


def _check_band_cuts(cuts: Any) -> None:
    try:
        ok = len(cuts) > 0 and all(_real(c) and 0 < float(c) < 1 for c in cuts)
    except TypeError:
        ok = False
    if not ok:
        raise FitError("band_cuts must be fractions between 0 and 1 by which the upper band "
                       "limit is lowered for the A∞ sensitivity, e.g. (0.1, 0.2, 0.3), got "
                       f"{cuts!r}")


_CHECKS: dict[str, Callable[[Any], None]] = {
    "order": _or_per_coupling("order", _check_order),
    "band": _or_per_coupling("band", _check_band),
    "ainf": _check_ainf,
    "tolerance": _number("tolerance", "a number >= 0 (the largest relerrK an accepted order may "
                         "have, e.g. 0.01 for 1 %)", lambda x: x >= 0),
    "r2_min": _number("r2_min", "a number <= 1 (the least R² of A and of B an accepted order must "
                      "reach, e.g. 0.99)", lambda x: x <= 1),
    "max_order": _integer_at_least("max_order", 2, "the highest order the search tries"),
    "wild_points": _or_per_coupling("wild_points", _check_wild_points),
    "passivity": _check_passivity,
    "weights": _or_per_coupling("weights", _check_weights),
    "symmetric": _flag("symmetric", none=True),
    "max_iter": _integer_at_least("max_iter", 0, "the cap on the SK iterations per fit"),
    "refine": _flag("refine"),
    "negligible": _number("negligible", "a number >= 0 (the coupling strength up to which an "
                          "off-diagonal coupling is skipped as noise; 0 fits every one)",
                          lambda x: x >= 0),
    "keep_points": _or_per_coupling("keep_points", _check_keep_points),
    "spread_tolerance": _number("spread_tolerance", "a number > 0 (the relative spread of the A∞ "
                                "estimate up to which it is called well determined, e.g. 0.02)",
                                lambda x: x > 0),
    "band_cuts": _check_band_cuts,
}


#: The defaults of every option (those of :func:`cummins.fit_radiation`): the one place they are
#: written, which the functions that take an option as a keyword use as its default.
DEFAULTS = FitOptions()
