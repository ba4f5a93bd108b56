"""Typed records of what was found beside a model: the ``info`` of a coupling's fit
(:class:`FitInfo`), of a MIMO radiation model (:class:`ModelInfo`) and of a Cummins model
(:class:`CumminsInfo`).

Each record declares every entry once, with its type and meaning. It reads as a read-only
mapping of the entries that are set, so ``info["relerrK_before_enforcement"]``,
``info.get("causality")``, ``dict(info)`` and ``{**info, ...}`` work as on the dict it replaces,
and the model file stores it as the same JSON. It refuses an entry it does not declare, or a
value of the wrong kind, with a :class:`cummins.ModelError` naming the entry (an undeclared
entry only under :data:`STRICT`, as in the tests; in use it is kept in :attr:`FitInfo.extra`
with a log warning); a model file written by another version may hold entries this one does
not know, which are kept in :attr:`FitInfo.extra` (:meth:`FitInfo.of` with ``strict=False``).

Examples
--------
>>> from cummins.records import FitInfo
>>> info = FitInfo.of({"order_rule": "given", "iterations": 7, "converged": True})
>>> info.order_rule, info["iterations"], sorted(info)
('given', 7, ['converged', 'iterations', 'order_rule'])
>>> FitInfo.of({"order_rul": "given"}, strict=True)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
cummins.errors.ModelError: CouplingFit.info: unknown entry 'order_rul' ...
"""

from __future__ import annotations

import dataclasses
import logging
import textwrap
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ModelError

__all__ = ["FitInfo", "ModelInfo", "CumminsInfo", "STRICT"]

log = logging.getLogger(__name__)

#: Whether a record made in this process refuses an entry it does not declare (a ModelError)
#: rather than keeping it in ``extra`` with a log warning. False in use, so that an entry a
#: rare path records before it is declared does not end a fit; the test suite sets it True
#: (tests/conftest.py), so that every path it reaches is held to the declarations.
STRICT = False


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


def _entry(doc: str) -> Any:
    """A record's entry: optional (None: not recorded), with its meaning."""
    return field(default=None, metadata={"doc": doc})


def _documented(cls: Any) -> Any:
    """``cls`` with an Entries section, from its fields' meanings, appended to its docstring
    (what ``help()`` shows)."""
    rows = [f"    {f.name} : {f.type}\n" + textwrap.fill(f.metadata["doc"], 92,
                                                      initial_indent=" " * 8,
                                                      subsequent_indent=" " * 8)
            for f in dataclasses.fields(cls) if f.name != "extra"]
    rows.append("    extra : Mapping[str, Any]\n        Entries of a model file written by "
                "another version, kept as read.")
    cls.__doc__ = f"{cls.__doc__}\n\n    Entries\n    -------\n" + "\n".join(rows) + "\n"
    # derived once per class: the entries in order and what each admits (read on every access)
    cls._ENTRIES = tuple(f.name for f in dataclasses.fields(cls) if f.name != "extra")
    cls._KIND_OF = {f.name: _KINDS[str(f.type).split("[")[0].split(" ")[0]]
                    for f in dataclasses.fields(cls) if f.name != "extra"}
    return cls


class _Record(Mapping[str, Any]):
    """A frozen dataclass of optional entries (None: not set) read as a mapping of the set
    ones, in declaration order, then :attr:`extra`."""

    _OWNER = ""
    _ENTRIES: tuple[str, ...] = ()
    _KIND_OF: dict[str, tuple[Callable[[Any], bool], str]] = {}
    extra: Mapping[str, Any]

    @classmethod
    def of(cls, value: Mapping[str, Any] | None = None, *, strict: bool | None = None) -> Any:
        """The record of ``value`` (a record of this class is returned as it is). An entry
        the record does not declare is a ModelError with ``strict=True`` (the test suite's
        default, :data:`STRICT`); otherwise (a file another version wrote, or a step of this
        version that records an entry not yet declared) it is kept in :attr:`extra`, the
        latter with a log warning: bookkeeping never costs a user the model."""
        if isinstance(value, cls):
            return value
        data = dict(value or {})
        unknown = {k: data.pop(k) for k in list(data) if k not in cls._KIND_OF}
        if unknown and (STRICT if strict is None else strict):
            k = next(iter(unknown))
            raise ModelError(
                f"{cls._OWNER}: unknown entry {k!r} (the entries are those of "
                f"cummins.records.{cls.__name__}: {', '.join(sorted(cls._ENTRIES))})")
        if unknown and strict is None:  # not a file read on purpose: a step of this version
            log.warning("%s: undeclared entries %s kept in extra (a defect of cummins: please "
                        "report it)", cls._OWNER, sorted(unknown))
        make: Any = cls
        return make(**data, extra=unknown)

    def __post_init__(self) -> None:
        for name, (ok, what) in self._KIND_OF.items():
            v = getattr(self, name)
            if v is not None and not ok(v):
                raise ModelError(f"{self._OWNER}.{name} must be {what}, got "
                                 f"{type(v).__name__} {v!r:.80}")

    def __getitem__(self, key: str) -> Any:
        if key in self._KIND_OF:
            v = getattr(self, key)
            if v is not None:
                return v
        elif key in self.extra:
            return self.extra[key]
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        for k in self._ENTRIES:
            if getattr(self, k) is not None:
                yield k
        yield from self.extra

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={self[k]!r}' for k in self)})"



@_documented
@dataclass(frozen=True, eq=False, repr=False)
class FitInfo(_Record):
    """What the identification of one coupling recorded beside its model
    (:attr:`cummins.CouplingFit.info`). Every entry is optional: None means not recorded
    (the step that records it did not run). Relative errors are fractions, not per cent."""

    _OWNER = "CouplingFit.info"

    # -- the order search (cummins.identify.order)
    order_rule: str | None = _entry(
        "How the order was chosen: 'lowest accepted order', 'best judged order: ...' (no "
        "order met every requirement; the reason follows) or 'given', then '; refined ...' "
        "where refined.")
    iterations: int | None = _entry("SK iterations of the chosen fit.")
    converged: bool | None = _entry("Whether those SK iterations converged.")
    peak_ratio: float | None = _entry(
        "max|K̂(jω)| over the guard grid ÷ max|K(jω_data)| (the peak guard).")
    reflected_poles: bool | None = _entry(
        "True when unstable poles of the fit were reflected into the left half-plane.")
    # -- what the fit is judged on beyond its metrics (cummins.identify.radiation)
    requirements_met: bool | None = _entry(
        "Whether the model meets every requirement of fit_radiation.")
    requirements_not_met: list[str] | None = _entry(
        "Each requirement missed, with its number (empty when all are met).")
    rise_past_band: float | None = _entry(
        "How far |K̂| rises again past the band, ÷ max|K(jω_data)| (a resonance beyond "
        "the data).")
    pole_max_over_omega_max: float | None = _entry("max|pole| ÷ the band's ω_max.")
    kernel_time: dict[str, Any] | None = _entry(
        "K̂'s retardation kernel against the data's "
        "(cummins.validate.metrics.kernel_agreement).")
    metrics_all_band: dict[str, Any] | None = _entry(
        "The metrics on every frequency of the band, the dropped ones included, and "
        "'points'.")
    causality: dict[str, Any] | None = _entry(
        "Where no order met the tolerance: a free-pole fit's cost against the stable "
        "model's (cummins.identify.order.causality_check): 'order', 'cost_free_poles', "
        "'cost_stable', 'unstable_poles', 'anticausal_share', 'consistent'.")
    spurious_resonances: list[Any] | None = _entry(
        "Spurious resonances subtracted from the data (cummins.identify.spurious), one "
        "mapping each.")
    # -- passivity of a diagonal coupling (cummins.identify.enforce_siso)
    passivity_enforced: bool | None = _entry("Whether passivity enforcement changed the model.")
    passivity_min_before: float | None = _entry("min Re K̂(jω) of the fit before [SI].")
    passivity_min_after: float | None = _entry("min Re K̂(jω) after enforcement [SI].")
    passivity_violation_bands: list[Any] | None = _entry(
        "[ω_lo, ω_hi] bands [rad/s] where the fit was not passive.")
    passivity_violation_bands_after: list[Any] | None = _entry(
        "The bands where the model still is not passive after enforcement (set only then).")
    passivity_enforcement: dict[str, Any] | None = _entry(
        "How enforcement went ('method', or the exact programme's record).")
    relerrK_before_enforcement: float | None = _entry(
        "relerrK of the stable fit before enforcement.")
    enforcement_cost_relerrK: float | None = _entry(
        "relerrK after enforcement − relerrK before.")
    passivity_screen: str | None = _entry(
        "Set where the order's passive model is only the dense-grid screen's estimate (the "
        "order was rejected on it without the exact enforcement).")
    passivity_poles_refitted: bool | None = _entry(
        "Whether the poles were refitted under passivity.")
    relerrK_passive_poles_kept: float | None = _entry(
        "relerrK of the passive model with the poles kept (beside the refitted one).")
    # -- the MIMO step (cummins.identify.apply_mimo_passivity)
    mimo_passivity: dict[str, Any] | None = _entry(
        "The MIMO step's cost on this coupling ('relerrK_before', 'relerrK_after', "
        "'ratio', ...).")
    mimo_shared_states: list[Any] | None = _entry(
        "[start, stop, influenced, radiating] of states a diagonal coupling shares with "
        "another coupling of its column (realised once, cummins.realize.radiation_model).")
    mimo_out_of_band_pairs: list[Any] | None = _entry(
        "[ω_c, ζ] of the pole pairs (zero residues to start) added just above the band "
        "and at violation frequencies, for the thorough MIMO enforcement.")
    compact: dict[str, Any] | None = _entry(
        "The common-pole refit of its group ('group', 'order', "
        "'relerrK_per_coupling_fit').")
    order_per_coupling_fit: int | None = _entry(
        "The order of the per-coupling fit before the MIMO step changed it.")
    # -- A∞ identified jointly (section 9, cummins.identify.joint)
    ainf_estimate: float | None = _entry("The estimate Â∞ [SI].")
    ainf_search_fits: int | None = _entry("Fits the search for Â∞ took.")
    ainf_search_converged: bool | None = _entry("Whether that search converged.")
    ainf_cost: float | None = _entry("The cost at Â∞.")
    A_at_omega_max: float | None = _entry("A(ω_max) [SI].")
    ainf_extrapolation: float | None = _entry("(Â∞ − A(ω_max)) / |Â∞|.")
    max_abs_added_mass: float | None = _entry("max|A(ω)| [SI].")
    ainf_variants: list[Any] | None = _entry(
        "The estimate at other orders and band limits, a mapping each ('order', "
        "'omega_max', 'ainf'); the first is the estimate itself.")
    ainf_range: list[float] | None = _entry("[min, max] of the variants [SI].")
    ainf_median: float | None = _entry("Their median [SI].")
    ainf_spread: float | None = _entry("max − min of the variants [SI].")
    ainf_relative_spread: float | None = _entry("The spread ÷ |Â∞|.")
    ainf_spread_vs_max_added_mass: float | None = _entry("The spread ÷ max|A(ω)|.")
    ainf_tail_sensitivity: float | None = _entry(
        "How far damping beyond the band could move Â∞, ÷ |Â∞| "
        "(cummins.identify.joint.tail_sensitivity).")
    ainf_well_determined: bool | None = _entry(
        "The relative spread and the tail sensitivity both within ainf_spread_tolerance.")
    ainf_spread_tolerance: float | None = _entry("The tolerance of that verdict.")
    extra: Mapping[str, Any] = field(default_factory=dict)


@_documented
@dataclass(frozen=True, eq=False, repr=False)
class ModelInfo(_Record):
    """What the making of a MIMO radiation model recorded beside it
    (:attr:`cummins.RadiationModel.info`): its assembly from the per-coupling fits, a
    common-pole refit, a passivity verdict or enforcement, or the file it was read from. Every
    entry is optional: None means not recorded."""

    _OWNER = "RadiationModel.info"

    # -- assembly (cummins.realize.radiation_model)
    n_states: int | None = _entry("States in all.")
    states_per_dof: list[int] | None = _entry("States per radiating DOF.")
    n_couplings: int | None = _entry("Couplings realised.")
    symmetric_fit: bool | None = _entry(
        "Whether only the upper triangle was fitted (K̂_ji = K̂_ij).")
    shared: list[Any] | None = _entry(
        "[influenced, radiating] pairs whose states are shared with another coupling's.")
    composite: dict[str, Any] | None = _entry(
        "'i,j' → the [start, stop] state ranges of a coupling realised in several pieces.")
    # -- a common-pole refit (cummins.identify.compact.fit_compact)
    method: str | None = _entry("What made the model.")
    groups: list[Any] | None = _entry(
        "Each group's record ('dofs', 'order', 'targets_met', 'peak_guard', 'poles', ...).")
    per_coupling: dict[str, Any] | None = _entry(
        "Each coupling's relerrK, against the per-coupling fit's where one was given.")
    reference_states: int | None = _entry(
        "States of the per-coupling model it is compared with.")
    frequency_scale: float | None = _entry("The frequency scale the fit was made on [rad/s].")
    # -- passivity (cummins.validate.passivity, cummins.identify.enforce_passivity)
    passivity: dict[str, Any] | None = _entry(
        "The exact MIMO test's report (PassivityReport.to_dict()).")
    mimo_enforcement: dict[str, Any] | None = _entry(
        "The MIMO enforcement: the bands before and each coupling's cost.")
    # -- read from a HydroDyn .ss file (cummins.read_hydrodyn_ss)
    header: str | None = _entry("The file's first line.")
    enabled: list[bool] | None = _entry("The DOF flags it enables.")
    file: str | None = _entry("The file read.")
    format: str | None = _entry("Its format.")
    extra: Mapping[str, Any] = field(default_factory=dict)


@_documented
@dataclass(frozen=True, eq=False, repr=False)
class CumminsInfo(_Record):
    """What the assembly of a Cummins model recorded (:attr:`cummins.CumminsModel.info`)."""

    _OWNER = "CumminsModel.info"

    radiation_source: str | None = _entry("Where the radiation model came from.")
    n_radiation_states: int | None = _entry("Its states.")
    hydro_source_file: str | None = _entry(
        "The data file the mass and stiffness were taken from, if any.")
    extra: Mapping[str, Any] = field(default_factory=dict)
