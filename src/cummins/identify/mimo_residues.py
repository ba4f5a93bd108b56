"""The residues of a MIMO radiation model as the unknowns of its passivity enforcement.

What both MIMO methods (the cutting planes of :mod:`cummins.identify.enforce_mimo` and the
residue perturbation of :mod:`cummins.identify.perturb`) share: the free residues of one
coupling or block (:class:`ResidueGroup`) and the model they assemble into, the numerator of
a realisation with new residues, the data the residues are fitted to (K(jω) of the fitted
dataset and its nearest passive version) and the result record
:class:`PassivityEnforcement`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import ModelError
from ..hydro import fitted_hydro
from ..kernels import kernel_response
from ..validate.passivity import PassivityReport, resolvent

__all__ = ["PassivityEnforcement", "ResidueGroup"]


#: Per-coupling weights use max(relerrK_before, floor) so that an exact coupling does not get an
#: infinite weight (1e-3: below every relerrK reached on real data).
RELERR_FLOOR = 1e-3
#: Rounds of re-weighting (weights × ratio³) that make the enforcement cost minimax-like.
MINIMAX_ROUNDS = 6


@dataclass
class ResidueGroup:
    """One set of free residues c (a fitted coupling, or one block of a model)."""

    key: tuple[str, str]
    A: np.ndarray
    B: np.ndarray  # (n,)
    c0: np.ndarray  # (n,)
    terms: list[tuple[int, int]]  # (influenced index, radiating index) realised with c
    omega: np.ndarray
    target: np.ndarray  # complex, at omega
    weight: float = 1.0

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def basis(self, w: np.ndarray) -> np.ndarray:
        """(len(w), n): K̂(jω) = basis @ c."""
        return resolvent(self.A, self.B, 1j * np.asarray(w, dtype=float))


def assemble_groups(groups: list[ResidueGroup], x: np.ndarray, nd: int) -> tuple[np.ndarray, ...]:
    """Block-diagonal (A, B, C): terms driven by the same DOF with identical (A, B) share
    their states (common-pole columns), every other term gets its own copy."""
    As: list[np.ndarray] = []
    Bcols: list[tuple[int, np.ndarray]] = []
    shared: dict[tuple[int, bytes, bytes], int] = {}
    outs: list[tuple[int, int, np.ndarray]] = []
    n = 0
    for g, c in zip(groups, split_residues(groups, x), strict=True):
        for i, j in g.terms:
            key = (j, g.A.tobytes(), g.B.tobytes())
            s0 = shared.get(key)
            if s0 is None:
                s0 = n
                shared[key] = s0
                As.append(g.A)
                Bcols.append((j, g.B))
                n += g.n
            outs.append((i, s0, c))
    A = scipy.linalg.block_diag(*As) if As else np.zeros((0, 0))
    B = np.zeros((n, nd))
    k = 0
    for (j, b), a in zip(Bcols, As, strict=True):
        B[k : k + a.shape[0], j] = b
        k += a.shape[0]
    C = np.zeros((nd, n))
    for i, s0, c in outs:
        C[i, s0 : s0 + c.size] += c
    return A, B, C


def split_residues(groups: list[ResidueGroup], x: np.ndarray) -> list[np.ndarray]:
    out, k = [], 0
    for g in groups:
        out.append(x[k : k + g.n])
        k += g.n
    return out


def group_offsets(groups: list[ResidueGroup]) -> list[int]:
    off, k = [], 0
    for g in groups:
        off.append(k)
        k += g.n
    return off


@dataclass(frozen=True)
class PassivityEnforcement:
    """Result of :func:`~cummins.identify.enforce_mimo.enforce_passivity`.

    Attributes
    ----------
    model
        The passive MIMO model (``passive`` set from the exact test).
    fit
        The new :class:`~cummins.models.RadiationFit` when a fit was given (None otherwise):
        same poles, new numerators, metrics re-measured against the data when ``hydro`` was
        given.
    report_before, report_after
        :class:`~cummins.validate.passivity.PassivityReport` of the input and of the result.
    cost
        ``{"i,j": {"relerrK_before", "relerrK_after", "ratio"}}`` per fitted coupling, measured
        against the data (``hydro``); without data ``{"i,j": {"relative_change"}}``, the
        relative change of the coupling's response at its fitted frequencies. When the data are
        not passive and were projected (``project_data``), also
        ``relerrK_passive_data_before``/``_after`` (the same measure against the nearest passive
        data, the enforcement's target) and ``data_distance_to_passive`` (‖K − K_passive‖/‖K‖:
        what no passive model can avoid, in units of relerrK).
    data_passive
        Whether B(ω) ⪰ 0 at every data frequency (None without data); see ``data_min_eig``.
    data_min_eig
        Smallest eigenvalue of the DOF-scaled B(ω) over the data (relative; None without data).
    iterations
        Cutting-plane rounds used.
    changed
        False when the input was already passive.
    """

    model: Any
    fit: Any
    report_before: PassivityReport
    report_after: PassivityReport
    cost: dict[str, dict[str, float]]
    data_passive: bool | None
    data_min_eig: float | None
    iterations: int
    changed: bool

    @property
    def passive(self) -> bool:
        return self.report_after.passive

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        return {
            "passive": bool(self.passive),
            "changed": bool(self.changed),
            "iterations": int(self.iterations),
            "bands_before": self.report_before.to_dict()["bands"],
            "margin_before": self.report_before.margin,
            "cost": self.cost,
            "data_passive": self.data_passive,
            "data_min_eig": self.data_min_eig,
        }


def fitted_data(fit: Any, hydro: Any) -> Any:
    """:func:`cummins.hydro.fitted_hydro`, or ``hydro`` when there is no fit or
    no data."""
    if hydro is None or fit is None:
        return hydro
    return fitted_hydro(hydro, fit)


def data_kernel(hydro: Any, dofs: tuple[str, ...], ainf: np.ndarray | None,
                ) -> tuple[np.ndarray, ...]:
    """(ω, K(jω) (nω, nd, nd), A(ω), B(ω)) of the dataset restricted to ``dofs``."""
    from ..conventions import DIM_INFLUENCED, DIM_OMEGA, DIM_RADIATING

    try:
        sub = hydro.sel({DIM_INFLUENCED: list(dofs), DIM_RADIATING: list(dofs)})
    except (KeyError, ValueError) as exc:
        raise ModelError(f"enforce_passivity: hydro lacks some of the DOFs {dofs}: {exc}") from None
    w = np.asarray(sub[DIM_OMEGA].values, dtype=float)
    Am = sub["added_mass"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    Bm = sub["radiation_damping"].transpose(DIM_OMEGA, DIM_INFLUENCED, DIM_RADIATING).values
    if ainf is None:
        if "added_mass_inf" not in sub:
            raise ModelError("enforce_passivity: hydro has no added_mass_inf and none was given")
        ainf = np.asarray(sub["added_mass_inf"].values, dtype=float)
    K = kernel_response(w, Am, Bm, ainf)
    return w, K, Am, Bm


def psd_projection(Bm: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Nearest PSD B(ω) (Frobenius) at each ω, the worst scaled eigenvalue, and where it is < 0.

    The test and the projection use D B D with D = diag(max_ω B_ii)^{-1/2}, so "negative"
    is relative to each DOF's own damping scale.
    """
    Bs = 0.5 * (Bm + np.swapaxes(Bm, 1, 2))
    p = np.abs(np.diagonal(Bs, axis1=1, axis2=2)).max(axis=0)
    p[p <= 0] = 1.0
    d = 1.0 / np.sqrt(p)
    Bsc = d[None, :, None] * Bs * d[None, None, :]
    lam, V = np.linalg.eigh(Bsc)
    worst = float(lam[:, 0].min())
    neg_w = lam[:, 0] < 0
    proj = np.einsum("wik,wk,wjk->wij", V, np.maximum(lam, 0.0), V)
    Bp = proj / d[None, :, None] / d[None, None, :]
    # keep the asymmetric part of the data (reciprocity noise) untouched
    Bp = Bp + 0.5 * (Bm - np.swapaxes(Bm, 1, 2))
    return Bp, worst, neg_w


def match_omega(wd: np.ndarray, wf: np.ndarray, key: Any) -> np.ndarray:
    idx = np.searchsorted(wd, wf)
    idx = np.clip(idx, 0, wd.size - 1)
    idx2 = np.clip(idx - 1, 0, wd.size - 1)
    best = np.where(np.abs(wd[idx] - wf) <= np.abs(wd[idx2] - wf), idx, idx2)
    if np.any(np.abs(wd[best] - wf) > 1e-9 * np.maximum(wf, 1e-12)):
        raise ModelError(
            f"enforce_passivity: coupling {key} was fitted at frequencies that are not in the "
            "given hydro data; pass the dataset that was fitted"
        )
    return best


def with_passive(model: Any, rep: PassivityReport, extra: dict | None = None) -> Any:
    from dataclasses import replace

    info = dict(model.info)
    info["passivity"] = rep.to_dict()
    if extra:
        info.update(extra)
    return replace(model, passive=bool(rep.passive), info=info)


def numerator_of(A: np.ndarray, B: np.ndarray, c: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Numerator (length n, descending) of c (sI − A)⁻¹ B over the monic ``den``.

    num(s) = K̂(s)·den(s) is sampled at N ≥ n points s_k = ω_s e^{2πik/N} on a circle of the
    poles' radius and read off by an FFT: in σ = s/ω_s the Vandermonde matrix is unitary, so no
    cancellation (unlike det(sI − A + Bc) − det(sI − A)).
    """
    n = A.shape[0]
    lam = np.abs(np.linalg.eigvals(A))
    ws = float(np.exp(np.mean(np.log(lam[lam > 0])))) if np.any(lam > 0) else 1.0
    N = 2 * n + 2
    sig = np.exp(2j * np.pi * np.arange(N) / N)
    sk = ws * sig
    vals = (resolvent(A, B, sk) @ c) * np.polyval(den, sk)
    beta = np.fft.fft(vals) / N  # beta[m] = coefficient of σ^m
    coef = np.real(beta[:n]) / ws ** np.arange(n)  # ascending in s
    return coef[::-1].copy()
