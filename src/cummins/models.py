"""Small frozen result objects: per-coupling fits, the MIMO radiation model, the Cummins model.

They hold numpy arrays, check themselves in ``__post_init__`` and compute nothing heavy. The
functions that make them live in ``identify``, ``realize`` and ``simulate``.

Conventions
-----------
- ``K̂(s) = num(s) / den(s)``, coefficients in descending powers of s, SI units, ``den`` monic.
- State space ``ẋ = A x + B u``, ``y = C x + D u`` with ``u`` the velocity of the radiating DOF
  and ``y`` the fluid-memory force μ on the influenced DOF (the radiation force is −μ).
  ``D`` is always zero (relative degree one).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ModelError
from .records import CumminsInfo, FitInfo, ModelInfo

__all__ = ["CouplingFit", "RadiationFit", "RadiationModel", "CumminsModel", "ss_frequency_response"]


def _arr(name: str, value: Any, ndim: int, dtype: Any = float) -> np.ndarray:
    a = np.array(value, dtype=dtype, copy=True)
    if a.ndim != ndim:
        raise ModelError(f"{name}: expected a {ndim}-D array, got shape {a.shape}")
    a.setflags(write=False)
    return a


def ss_frequency_response(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, omega: np.ndarray
) -> np.ndarray:
    """``C (jωI − A)^{-1} B + D`` at each ω; returns shape (n_ω, n_out, n_in).

    Uses one eigendecomposition of A when it is well conditioned (fast for many frequencies)
    and falls back to a solve per frequency otherwise.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (w.size, *D.shape)).copy()
    lam, V = np.linalg.eig(A)
    cond = np.linalg.cond(V)
    if np.isfinite(cond) and cond < 1e8:
        Vi_B = np.linalg.solve(V, B.astype(complex))
        CV = C.astype(complex) @ V
        inv = 1.0 / (1j * w[:, None] - lam[None, :])  # (nw, n)
        H = np.einsum("ok,wk,ki->woi", CV, inv, Vi_B)
    else:
        eye = np.eye(n)
        H = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
        for k, wk in enumerate(w):
            H[k] = C @ np.linalg.solve(1j * wk * eye - A, B)
    return H + D[None, :, :]


@dataclass(frozen=True)
class CouplingFit:
    """The identified fluid-memory model of one coupling K̂_ij(s).

    Attributes
    ----------
    influenced_dof, radiating_dof
        DOF names: force on ``influenced_dof`` due to the velocity of ``radiating_dof``.
    order
        n = deg(den); deg(num) = n − 1 and num(0) = 0 (zero at s = 0, relative degree 1).
    num, den
        Coefficients of K̂(s) in descending powers of s [SI]; ``den`` is monic.
    A, B, C, D
        A state-space realisation (n×n, n×1, 1×n, 1×1; D = 0).
    stable
        All poles strictly in the left half-plane.
    passive
        For diagonal couplings, Re K̂(jω) ≥ 0 for all ω (decided exactly); None for
        off-diagonal couplings, where passivity is not required.
    metrics
        ``R2A``, ``R2B``, ``relerrK``, ``relerrA``, ``relerrB`` on the fitted band.
    band
        (ω_min, ω_max) [rad/s] of the data used.
    omega
        The frequencies actually used [rad/s].
    dropped
        ``((ω, reason), ...)`` of points removed before fitting.
    order_selection
        The cost-versus-order curve: ``{"order": [...], "relerrK": [...], "R2A": [...],
        "R2B": [...], "accepted": [...]}`` (lists of equal length), empty when the order was
        given.
    added_mass_inf
        A∞_ij used to form K(jω) [SI]: the data's value, or the joint estimate.
    ainf_estimated
        True when ``added_mass_inf`` was identified jointly (section 9).
    info
        What the identification recorded beside the model (the order rule, convergence,
        passivity enforcement and its cost, the requirements met, the A∞ sensitivity, ...):
        a :class:`cummins.records.FitInfo`, which reads as a mapping of its set entries. A
        mapping given here is made one (an entry it does not declare is a ModelError).
    """

    influenced_dof: str
    radiating_dof: str
    order: int
    num: np.ndarray
    den: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    stable: bool
    passive: bool | None
    metrics: Mapping[str, float]
    band: tuple[float, float]
    omega: np.ndarray
    dropped: tuple[tuple[float, str], ...] = ()
    order_selection: Mapping[str, list[Any]] = field(default_factory=dict)
    added_mass_inf: float = 0.0
    ainf_estimated: bool = False
    info: FitInfo = field(default_factory=FitInfo)

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", FitInfo.of(self.info))
        n = int(self.order)
        for name, ndim in (("num", 1), ("den", 1), ("omega", 1)):
            object.__setattr__(self, name, _arr(name, getattr(self, name), ndim))
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, _arr(name, getattr(self, name), 2))
        if n < 1:
            raise ModelError(f"order must be >= 1, got {n}")
        if self.den.size != n + 1 or self.den[0] != 1.0:
            raise ModelError(f"den must be monic of degree {n}, got {self.den}")
        if self.num.size > n:
            raise ModelError(
                f"num must have degree < {n} (strictly proper), got {self.num.size - 1}"
            )
        if self.A.shape != (n, n) or self.B.shape != (n, 1) or self.C.shape != (1, n):
            raise ModelError(
                f"realisation shapes {self.A.shape}, {self.B.shape}, {self.C.shape} do not "
                f"match order {n}"
            )
        if self.D.shape != (1, 1) or self.D[0, 0] != 0.0:
            raise ModelError("D must be the 1x1 zero matrix (relative degree one)")
        object.__setattr__(self, "band", (float(self.band[0]), float(self.band[1])))

    @property
    def key(self) -> tuple[str, str]:
        return (self.influenced_dof, self.radiating_dof)

    @property
    def is_diagonal(self) -> bool:
        return self.influenced_dof == self.radiating_dof

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """K̂(jω) [SI] at the frequencies ``omega`` [rad/s]."""
        return ss_frequency_response(self.A, self.B, self.C, self.D, omega)[:, 0, 0]

    def added_mass(self, omega: np.ndarray) -> np.ndarray:
        """Â(ω) = Im{K̂(jω)/ω} + A∞, eq. (52)."""
        w = np.asarray(omega, dtype=float)
        return np.imag(self.frequency_response(w) / w) + self.added_mass_inf

    def damping(self, omega: np.ndarray) -> np.ndarray:
        """B̂(ω) = Re{K̂(jω)}, eq. (53)."""
        return np.real(self.frequency_response(omega))


@dataclass(frozen=True)
class RadiationFit:
    """The fits of every coupling of one dataset.

    Attributes
    ----------
    couplings
        ``{(influenced_dof, radiating_dof): CouplingFit}`` for every fitted coupling.
    dofs
        All DOF names of the dataset, in order.
    added_mass_inf
        The n×n A∞ used (data) or estimated (joint identification), SI.
    ainf_mode
        ``"data"`` or ``"estimate"``.
    symmetric
        True when only the upper triangle (i <= j in DOF order) was fitted because the data are
        reciprocal (A_ij = A_ji, B_ij = B_ji); K̂_ji is then K̂_ij. :meth:`get` handles both.
    options
        Every choice of the run (band, orders, tolerances, ...), JSON-serialisable.
    source
        ``{"file": ..., "format": ..., "sha256": ...}`` of the input.
    version
        cummins version that produced the fit.
    """

    couplings: Mapping[tuple[str, str], CouplingFit]
    dofs: tuple[str, ...]
    added_mass_inf: np.ndarray
    ainf_mode: str = "data"
    symmetric: bool = True
    options: Mapping[str, Any] = field(default_factory=dict)
    source: Mapping[str, Any] = field(default_factory=dict)
    version: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "dofs", tuple(str(d) for d in self.dofs))
        n = len(self.dofs)
        ainf = _arr("added_mass_inf", self.added_mass_inf, 2)
        if ainf.shape != (n, n):
            raise ModelError(f"added_mass_inf must be ({n}, {n}), got {ainf.shape}")
        object.__setattr__(self, "added_mass_inf", ainf)
        for key, fit in self.couplings.items():
            if key != fit.key:
                raise ModelError(f"coupling stored under {key} is {fit.key}")
            if key[0] not in self.dofs or key[1] not in self.dofs:
                raise ModelError(f"coupling {key} names a DOF outside {self.dofs}")

    def __getitem__(self, key: tuple[str, str]) -> CouplingFit:
        return self.couplings[key]

    def get(self, influenced: str, radiating: str) -> CouplingFit | None:
        """The fit realising K̂[influenced, radiating] (the mirrored one if symmetric), or None."""
        fit = self.couplings.get((influenced, radiating))
        if fit is None and self.symmetric:
            fit = self.couplings.get((radiating, influenced))
        return fit

    @property
    def all_stable(self) -> bool:
        return all(f.stable for f in self.couplings.values())

    @property
    def all_passive(self) -> bool:
        """Every diagonal coupling passive (the per-coupling requirement of the paper)."""
        return all(f.passive for f in self.couplings.values() if f.is_diagonal)

    @property
    def total_order(self) -> int:
        return sum(f.order for f in self.couplings.values())


@dataclass(frozen=True)
class RadiationModel:
    """The MIMO fluid-memory model μ = K̂(s) ξ̇ of the whole body (or bodies), eq. (20).

    Attributes
    ----------
    A, B, C, D
        ``ẋ = A x + B ξ̇``, ``μ = C x + D ξ̇``; B is (n_states, n_dof), C is (n_dof, n_states),
        D is zero.
    dofs
        DOF names of the input ξ̇ and the output μ.
    state_dof
        For each state, the index of the radiating DOF whose velocity drives it (states are
        grouped by radiating DOF, in DOF order).
    blocks
        ``{(influenced, radiating): (start, stop)}`` the state range realising each coupling
        (couplings realised once by reciprocity share a range; the range's output row is
        listed under each).
    passive
        Result of the exact MIMO passivity test, or None if not checked.
    info
        What its making recorded (assembly, common-pole refit, passivity report and
        enforcement, the file it was read from): a :class:`cummins.records.ModelInfo`, which
        reads as a mapping of its set entries; a mapping given here is made one.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dofs: tuple[str, ...]
    state_dof: np.ndarray
    blocks: Mapping[tuple[str, str], tuple[int, int]] = field(default_factory=dict)
    passive: bool | None = None
    info: ModelInfo = field(default_factory=ModelInfo)

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", ModelInfo.of(self.info))
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, _arr(name, getattr(self, name), 2))
        object.__setattr__(self, "dofs", tuple(str(d) for d in self.dofs))
        object.__setattr__(self, "state_dof", _arr("state_dof", self.state_dof, 1, int))
        ns, nd = self.A.shape[0], len(self.dofs)
        if self.A.shape != (ns, ns) or self.B.shape != (ns, nd) or self.C.shape != (nd, ns):
            raise ModelError(
                f"shapes A{self.A.shape} B{self.B.shape} C{self.C.shape} do not fit "
                f"{ns} states and {nd} DOFs"
            )
        if self.D.shape != (nd, nd):
            raise ModelError(f"D must be ({nd}, {nd}), got {self.D.shape}")
        if self.state_dof.shape != (ns,):
            raise ModelError(f"state_dof must have {ns} entries, got {self.state_dof.shape}")

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """K̂(jω), shape (n_ω, n_dof, n_dof) [SI]."""
        return ss_frequency_response(self.A, self.B, self.C, self.D, omega)


@dataclass(frozen=True)
class CumminsModel:
    """The Cummins equation (4) with a state-space radiation model.

    (M + A∞) ξ̈ + μ + (G + G_extra) ξ + B_extra ξ̇ = τ_exc, μ = K̂(s) ξ̇.

    Attributes
    ----------
    dofs
        DOF names.
    mass
        Rigid-body inertia M [SI].
    added_mass_inf
        A∞ [SI].
    stiffness
        Hydrostatic (and gravitational) restoring G [SI].
    radiation
        The MIMO fluid-memory model.
    extra_damping, extra_stiffness
        Optional linear damping (viscous) and stiffness (moorings) [SI]; zeros by default.
    info
        Provenance: a :class:`cummins.records.CumminsInfo` (a mapping given here is made one).
    """

    dofs: tuple[str, ...]
    mass: np.ndarray
    added_mass_inf: np.ndarray
    stiffness: np.ndarray
    radiation: RadiationModel
    extra_damping: np.ndarray | None = None
    extra_stiffness: np.ndarray | None = None
    info: CumminsInfo = field(default_factory=CumminsInfo)

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", CumminsInfo.of(self.info))
        object.__setattr__(self, "dofs", tuple(str(d) for d in self.dofs))
        n = len(self.dofs)
        for name in ("mass", "added_mass_inf", "stiffness", "extra_damping", "extra_stiffness"):
            v = getattr(self, name)
            v = np.zeros((n, n)) if v is None else v
            a = _arr(name, v, 2)
            if a.shape != (n, n):
                raise ModelError(f"{name} must be ({n}, {n}), got {a.shape}")
            object.__setattr__(self, name, a)
        if self.radiation.dofs != self.dofs:
            raise ModelError(f"radiation model DOFs {self.radiation.dofs} differ from {self.dofs}")

    @property
    def n_states(self) -> int:
        """States of the whole model: 2 n_dof (ξ, ξ̇) plus the radiation states."""
        return 2 * len(self.dofs) + self.radiation.n_states

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D): input τ_exc, outputs [ξ; ξ̇], states [ξ, ξ̇, x_rad].

        The Cummins equation (4) as one LTI system, D = 0::

            ξ̇      = v
            v̇      = (M + A∞)⁻¹ (τ − (G + G_e) ξ − (B_e + D_rad) v − C_rad x_rad)
            ẋ_rad  = A_rad x_rad + B_rad v

        Shapes (n_z, n_z), (n_z, n), (2n, n_z), (2n, n) with n_z = 2n + n_rad.

        References
        ----------
        T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
        radiation-force models of ships and offshore structures", Modeling, Identification and
        Control 30(1):1-15.

        Examples
        --------
        >>> import cummins
        >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))  # holds M and G
        >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
        ...                             order=6, workers=1)
        >>> A, B, C, D = cummins.cummins_model(fit, hydro).state_space()
        >>> A.shape, B.shape, C.shape, D.shape  # n = 6 DOFs, 12 radiation states
        ((24, 24), (24, 6), (12, 24), (12, 6))
        """
        n = len(self.dofs)
        rad = self.radiation
        nr = rad.n_states
        Mt = self.mass + self.added_mass_inf
        Mi = np.linalg.inv(Mt)
        G = self.stiffness + self.extra_stiffness
        Bd = self.extra_damping + rad.D
        nz = 2 * n + nr
        A = np.zeros((nz, nz))
        A[:n, n : 2 * n] = np.eye(n)
        A[n : 2 * n, :n] = -Mi @ G
        A[n : 2 * n, n : 2 * n] = -Mi @ Bd
        A[n : 2 * n, 2 * n :] = -Mi @ rad.C
        A[2 * n :, n : 2 * n] = rad.B
        A[2 * n :, 2 * n :] = rad.A
        B = np.zeros((nz, n))
        B[n : 2 * n] = Mi
        C = np.zeros((2 * n, nz))
        C[:, : 2 * n] = np.eye(2 * n)
        D = np.zeros((2 * n, n))
        return A, B, C, D
