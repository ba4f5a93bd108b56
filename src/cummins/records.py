"""Typed records of what was found beside a model: the ``info`` of a coupling's fit
(:class:`FitInfo`), of a MIMO radiation model (:class:`ModelInfo`) and of a Cummins model
(:class:`CumminsInfo`).

Each record declares every entry once, with its type and meaning. It reads as a read-only
mapping of the entries that are set, so ``info["relerrK_before_enforcement"]``,
``info.get("causality")``, ``dict(info)`` and ``{**info, ...}`` work as on the dict it replaces,
and the model file stores it as the same JSON. It refuses an entry it does not declare, or a
value of the wrong kind, with a :class:`cummins.ModelError` naming the entry; a model file
written by another version may hold entries this one does not know, which are kept in
:attr:`FitInfo.extra` (:meth:`FitInfo.of` with ``strict=False``).

Examples
--------
>>> from cummins.records import FitInfo
>>> info = FitInfo.of({"order_rule": "given", "iterations": 7, "converged": True})
>>> info.order_rule, info["iterations"], sorted(info)
('given', 7, ['converged', 'iterations', 'order_rule'])
>>> FitInfo.of({"order_rul": "given"})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
cummins.errors.ModelError: CouplingFit.info: unknown entry 'order_rul' ...
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ModelError

__all__ = ["FitInfo", "ModelInfo", "CumminsInfo"]


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(
        v, (bool, np.bool_))


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


#: What a field's declared type admits, by the type's name (the annotation up to "[" or " |").
_KINDS = {
    "float": (_is_number, "a number"),
    "int": (_is_int, "an integer"),
    "bool": (lambda v: isinstance(v, (bool, np.bool_)), "True or False"),
    "str": (lambda v: isinstance(v, str), "a string"),
    "list": (lambda v: isinstance(v, (list, tuple)), "a list"),
    "dict": (lambda v: isinstance(v, Mapping), "a mapping"),
}


class _Record(Mapping[str, Any]):
    """A frozen dataclass of optional entries (None: not set) read as a mapping of the set
    ones, in declaration order, then :attr:`extra`."""

    _OWNER = ""
    extra: Mapping[str, Any]

    @classmethod
    def of(cls, value: Mapping[str, Any] | None = None, *, strict: bool = True) -> Any:
        """The record of ``value`` (a record of this class is returned as it is). An entry
        the record does not declare is a ModelError, or with ``strict=False`` (reading a file
        another version wrote) kept in :attr:`extra`."""
        if isinstance(value, cls):
            return value
        data = dict(value or {})
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}  # type: ignore[arg-type]
        unknown = {k: data.pop(k) for k in list(data) if k not in names}
        extra = dict(data.pop("extra", None) or {}) if "extra" in data else {}
        if unknown and strict:
            k = next(iter(unknown))
            raise ModelError(
                f"{cls._OWNER}: unknown entry {k!r} (the entries are those of "
                f"cummins.records.{cls.__name__}: {', '.join(sorted(names))})")
        make: Any = cls
        return make(**data, extra={**extra, **unknown})

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            if f.name == "extra" or v is None:
                continue
            kind = str(f.type).split("[")[0].split(" ")[0]
            ok, what = _KINDS[kind]
            if not ok(v):
                raise ModelError(f"{self._OWNER}.{f.name} must be {what}, got "
                                 f"{type(v).__name__} {v!r:.80}")

    def __getitem__(self, key: str) -> Any:
        if key != "extra" and key in self._names():
            v = getattr(self, key)
            if v is not None:
                return v
        elif key in self.extra:
            return self.extra[key]
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        for k in self._names():
            if getattr(self, k) is not None:
                yield k
        yield from self.extra

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={self[k]!r}' for k in self)})"

    @classmethod
    def _names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls)  # type: ignore[arg-type]
                     if f.name != "extra")


@dataclass(frozen=True, eq=False, repr=False)
class FitInfo(_Record):
    """What the identification of one coupling recorded beside its model
    (:attr:`cummins.CouplingFit.info`). Every entry is optional: None means not recorded
    (the step that records it did not run). Relative errors are fractions, not per cent."""

    _OWNER = "CouplingFit.info"

    # -- the order search (cummins.identify.order)
    #: How the order was chosen: "lowest accepted order", "best judged order: ..." (no order
    #: met every requirement; the reason follows), "given"; "; refined ..." when refined.
    order_rule: str | None = None
    #: SK iterations of the chosen fit, and whether they converged.
    iterations: int | None = None
    converged: bool | None = None
    #: max|K̂(jω)| over the guard grid ÷ max|K(jω_data)| (the peak guard).
    peak_ratio: float | None = None
    #: True when unstable poles of the fit were reflected into the left half-plane.
    reflected_poles: bool | None = None
    # -- what the fit is judged on beyond its metrics (cummins.identify.radiation)
    #: Whether every requirement of fit_radiation is met, and each one missed with its number.
    requirements_met: bool | None = None
    requirements_not_met: list[str] | None = None
    #: max|K̂| past the band ÷ max|K(jω_data)| beyond the rise at the band's end (a resonance
    #: beyond the data).
    rise_past_band: float | None = None
    #: max|pole| ÷ the band's ω_max.
    pole_max_over_omega_max: float | None = None
    #: K̂'s retardation kernel against the data's (cummins.validate.metrics.kernel_agreement).
    kernel_time: dict[str, Any] | None = None
    #: The metrics on every frequency of the band, the dropped ones included, and "points".
    metrics_all_band: dict[str, Any] | None = None
    #: Where no order met the tolerance: a free-pole fit's cost against the stable model's
    #: (cummins.identify.order.causality_check): "order", "cost_free_poles", "cost_stable",
    #: "unstable_poles", "anticausal_share", "consistent".
    causality: dict[str, Any] | None = None
    #: Spurious resonances subtracted from the data (cummins.identify.spurious), one mapping
    #: each.
    spurious_resonances: list[Any] | None = None
    # -- passivity of a diagonal coupling (cummins.identify.enforce_siso)
    #: Whether enforcement changed the model, and min Re K̂(jω) before and after [SI].
    passivity_enforced: bool | None = None
    passivity_min_before: float | None = None
    passivity_min_after: float | None = None
    #: [ω_lo, ω_hi] bands [rad/s] where the fitted model was not passive, and where the model
    #: still is not after enforcement (set only then).
    passivity_violation_bands: list[Any] | None = None
    passivity_violation_bands_after: list[Any] | None = None
    #: How enforcement went ("method", or the exact programme's record).
    passivity_enforcement: dict[str, Any] | None = None
    #: relerrK of the stable fit before enforcement, and relerrK(after) − relerrK(before).
    relerrK_before_enforcement: float | None = None
    enforcement_cost_relerrK: float | None = None
    #: Whether the poles were refitted under passivity, and the relerrK of the passive model
    #: with the poles kept.
    passivity_poles_refitted: bool | None = None
    relerrK_passive_poles_kept: float | None = None
    # -- the MIMO step (cummins.identify.apply_mimo_passivity)
    #: Its cost on this coupling ("relerrK_before", "relerrK_after", "ratio", ...).
    mimo_passivity: dict[str, Any] | None = None
    #: [start, stop, influenced, radiating] of states a diagonal coupling shares with another
    #: coupling of its column (realised once, cummins.realize.radiation_model).
    mimo_shared_states: list[Any] | None = None
    #: [ω_c, ζ] of the pole pairs (zero residues to start) added just above the band and at
    #: violation frequencies, for the thorough MIMO enforcement to place residues on.
    mimo_out_of_band_pairs: list[Any] | None = None
    #: The common-pole refit of its group ("group", "order", "relerrK_per_coupling_fit").
    compact: dict[str, Any] | None = None
    #: The order of the per-coupling fit before the MIMO step changed it.
    order_per_coupling_fit: int | None = None
    # -- A∞ identified jointly (section 9, cummins.identify.joint)
    #: Â∞ [SI]; the fits its search took, whether it converged, and its cost.
    ainf_estimate: float | None = None
    ainf_search_fits: int | None = None
    ainf_search_converged: bool | None = None
    ainf_cost: float | None = None
    #: A(ω_max) [SI], (Â∞ − A(ω_max))/|Â∞|, and max|A(ω)| [SI].
    A_at_omega_max: float | None = None
    ainf_extrapolation: float | None = None
    max_abs_added_mass: float | None = None
    #: The estimate over other orders and band limits ("order", "omega_max", "ainf" each; the
    #: first is the estimate), their [min, max], median and spread [SI], spread ÷ |Â∞| and
    #: ÷ max|A|.
    ainf_variants: list[Any] | None = None
    ainf_range: list[float] | None = None
    ainf_median: float | None = None
    ainf_spread: float | None = None
    ainf_relative_spread: float | None = None
    ainf_spread_vs_max_added_mass: float | None = None
    #: How far damping beyond the band could move Â∞, as a fraction of |Â∞|
    #: (cummins.identify.joint.tail_sensitivity).
    ainf_tail_sensitivity: float | None = None
    #: Both the relative spread and the tail sensitivity within ``ainf_spread_tolerance``.
    ainf_well_determined: bool | None = None
    ainf_spread_tolerance: float | None = None
    #: Entries of a model file written by another version, kept as read.
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False, repr=False)
class ModelInfo(_Record):
    """What the making of a MIMO radiation model recorded beside it
    (:attr:`cummins.RadiationModel.info`): its assembly from the per-coupling fits, a
    common-pole refit, a passivity verdict or enforcement, or the file it was read from. Every
    entry is optional: None means not recorded."""

    _OWNER = "RadiationModel.info"

    # -- assembly (cummins.realize.radiation_model; a model file read back)
    #: States in all, and per radiating DOF.
    n_states: int | None = None
    states_per_dof: list[int] | None = None
    #: Couplings realised, and whether only the upper triangle was fitted (K̂_ji = K̂_ij).
    n_couplings: int | None = None
    symmetric_fit: bool | None = None
    #: [influenced, radiating] pairs whose states are shared with another coupling's.
    shared: list[Any] | None = None
    #: "i,j" → the [start, stop] state ranges of a coupling realised in several pieces.
    composite: dict[str, Any] | None = None
    # -- a common-pole refit (cummins.identify.compact.fit_compact)
    #: What made it, each group's record ("dofs", "order", "targets_met", "peak_guard",
    #: "poles", ...), and each coupling's relerrK against the per-coupling fit.
    method: str | None = None
    groups: list[Any] | None = None
    per_coupling: dict[str, Any] | None = None
    #: States of the per-coupling model it is compared with, and the frequency scale [rad/s]
    #: the fit was made on.
    reference_states: int | None = None
    frequency_scale: float | None = None
    # -- passivity (cummins.validate.passivity, cummins.identify.enforce_passivity)
    #: The exact MIMO test's report (PassivityReport.to_dict()).
    passivity: dict[str, Any] | None = None
    #: The MIMO enforcement: the bands before and each coupling's cost.
    mimo_enforcement: dict[str, Any] | None = None
    # -- read from a HydroDyn .ss file (cummins.read_hydrodyn_ss)
    #: Its first line, the DOF flags it enables, the file and its format.
    header: str | None = None
    enabled: list[bool] | None = None
    file: str | None = None
    format: str | None = None
    #: Entries of a model written by another version, kept as read.
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False, repr=False)
class CumminsInfo(_Record):
    """What the assembly of a Cummins model recorded (:attr:`cummins.CumminsModel.info`)."""

    _OWNER = "CumminsModel.info"

    #: Where the radiation model came from, and its states.
    radiation_source: str | None = None
    n_radiation_states: int | None = None
    #: The data file the mass and stiffness were read with, if any.
    hydro_source_file: str | None = None
    #: Entries of a model written by another version, kept as read.
    extra: Mapping[str, Any] = field(default_factory=dict)
