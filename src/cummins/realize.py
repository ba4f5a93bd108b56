"""Transfer function -> state space, and the MIMO assembly of all couplings (eq. (20)).

Realisations are built in a real block-diagonal (modal) form when the poles are distinct,
which stays well conditioned at high orders, and in a balanced companion form otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg

from .errors import ModelError
from .models import CouplingFit, CumminsModel, RadiationFit, RadiationModel
from .records import ModelInfo

__all__ = ["realize", "radiation_model", "as_radiation_model"]


def _companion(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
    n = den.size - 1
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    if n > 1:
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, n))
    C[0, n - num.size :] = num
    # Diagonal similarity that balances A (scales states, not the transfer function).
    _, (scale, perm) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T = np.diag(scale)
    Ti = np.diag(1.0 / scale)
    return Ti @ A @ T, Ti @ B, C @ T


def _modal(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...] | None:
    """Real modal realisation from poles and residues; None if poles are (nearly) repeated."""
    p = np.roots(den)
    n = p.size
    if n == 0:
        return None
    sep = np.where(np.eye(n, dtype=bool), np.inf, np.abs(p[:, None] - p[None, :]))
    if sep.min() < 1e-6 * max(np.abs(p).max(), 1e-300):
        return None
    dden = np.polyder(den)
    r = np.polyval(num, p) / np.polyval(dden, p)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    used = np.zeros(n, dtype=bool)
    k = 0
    tol = 1e-9 * max(np.abs(p).max(), 1.0)
    for i in range(n):
        if used[i]:
            continue
        if abs(p[i].imag) <= tol:
            A[k, k] = p[i].real
            B[k, 0] = 1.0
            C[0, k] = r[i].real
            used[i] = True
            k += 1
            continue
        # pair with its conjugate
        dist = np.abs(p - np.conj(p[i]))
        dist[used] = np.inf
        dist[i] = np.inf
        j = int(np.argmin(dist))
        used[i] = used[j] = True
        s, w = p[i].real, abs(p[i].imag)
        ri = r[i] if p[i].imag > 0 else r[j]
        # r/(s-p) + conj(r)/(s-conj p) realised with A = [[s, w], [-w, s]], B = [0; 2] ...
        A[k : k + 2, k : k + 2] = [[s, w], [-w, s]]
        B[k, 0], B[k + 1, 0] = 0.0, 2.0
        C[0, k], C[0, k + 1] = -ri.imag, ri.real
        # check: C (sI-A)^-1 B = 2[(s-σ)Re r - ω Im r]/((s-σ)^2+ω^2) = r/(s-p)+c.c.
        k += 2
    return A, B, C


def realize(
    num: np.ndarray, den: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A state-space realisation (A, B, C, D) of the strictly proper num(s)/den(s).

    Parameters
    ----------
    num, den
        Coefficients in descending powers of s; ``den`` monic (it is normalised if not),
        deg(num) < deg(den).

    Returns
    -------
    A, B, C, D
        n×n, n×1, 1×n and the 1×1 zero matrix.
    """
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if den.size < 2:
        raise ModelError("den must have degree >= 1")
    if num.size == 0:
        num = np.zeros(1)
    num, den = num / den[0], den / den[0]
    if num.size >= den.size:
        raise ModelError(
            f"num/den must be strictly proper: deg num = {num.size - 1}, deg den = {den.size - 1}"
        )
    modal = _modal(num, den)
    if modal is not None and not _realises(modal, num, den):
        # Close (not repeated) poles give large, cancelling residues: the modal form then loses
        # digits against num/den, which define the model; the balanced companion form does not.
        modal = None
    A, B, C = modal if modal is not None else _companion(num, den)
    return A, B, C, np.zeros((1, 1))


def _realises(
    abc: tuple[np.ndarray, ...], num: np.ndarray, den: np.ndarray, rtol: float = 1e-9
) -> bool:
    """True if the realisation reproduces num/den to ``rtol`` of its peak around its poles."""
    from .models import ss_frequency_response

    A, B, C = abc
    mag = np.abs(np.linalg.eigvals(A))
    lo, hi = max(mag.min(), 1e-12), max(mag.max(), 1e-12)
    w = np.concatenate([np.geomspace(lo / 10, hi * 10, 60), mag[mag > 0]])
    s = 1j * w
    ref = np.polyval(num, s) / np.polyval(den, s)
    got = ss_frequency_response(A, B, C, np.zeros((1, 1)), w)[:, 0, 0]
    return bool(np.abs(got - ref).max() <= rtol * np.abs(ref).max())


def _pieces(cf: CouplingFit | None) -> list[tuple[int, int]]:
    """State ranges of a coupling's realisation that may be realised on their own: the whole
    realisation, or, for a coupling listing ``info["mimo_shared_states"]`` (terms added by
    :func:`cummins.identify.perturb.perturb_residues` on the states of other couplings of
    its column), its own part and each listed range, when A is block diagonal over them."""
    if cf is None:
        return []
    n = cf.A.shape[0]
    spec = cf.info.mimo_shared_states
    if not spec:
        return [(0, n)]
    cuts = [(int(s[0]), int(s[1])) for s in spec]
    ranges = [(0, cuts[0][0]), *cuts]
    gaps = any(a[1] != b[0] for a, b in zip(ranges[:-1], ranges[1:], strict=True))
    if ranges[-1][1] != n or gaps:
        return [(0, n)]
    mask = np.zeros((n, n), dtype=bool)
    for a0, a1 in ranges:
        mask[a0:a1, a0:a1] = True
    if np.any(cf.A[~mask] != 0):
        return [(0, n)]
    return ranges


def radiation_model(
    fit: RadiationFit,
    *,
    couplings: Sequence[tuple[str, str]] | None = None,
) -> RadiationModel:
    """All fitted couplings of (20) in one state-space model μ = K̂(s) ξ̇.

    Parameters
    ----------
    fit
        The per-coupling fits. When ``fit.symmetric`` only the upper triangle was fitted and
        K̂_ji = K̂_ij is taken from the mirrored fit (:meth:`RadiationFit.get`).
    couplings
        (influenced, radiating) pairs to include; default every pair with a fit (both
        triangles for symmetric fits). Pairs without a fit raise :class:`ModelError`.

    Returns
    -------
    RadiationModel
        ``ẋ = A x + B ξ̇``, ``μ = C x``, D = 0. States are grouped in contiguous blocks per
        radiating DOF, in DOF order (block j holds every coupling driven by ξ̇_j, the layout of
        OpenFAST HydroDyn ``.ss`` files); ``state_dof[k]`` is the radiating DOF index of state
        k, ``blocks[(i, j)]`` the state range realising K̂_ij, and ``info`` holds
        ``n_states``, ``states_per_dof`` and the list of ``shared`` couplings.

    Notes
    -----
    Reciprocity (K̂_ij = K̂_ji) does not let K̂_ij and K̂_ji share states in a model driven by
    velocities: the states of K̂_ij are driven by ξ̇_j, those of K̂_ji by ξ̇_i, so each needs
    its own copy (the coupling is *fitted* once, and realised twice). What can be shared
    exactly is within one column: couplings driven by the same ξ̇_j whose SISO realisations
    have identical (A, B) (for example the same denominator realised by :func:`realize`,
    whose A and B depend on the denominator only) use one set of states with one output row
    each. Independently fitted couplings have different poles, so in practice the model is
    the block-diagonal union of the SISO realisations; the sharing costs nothing when it
    does not apply. A minimal MIMO realisation across columns (Gilbert/Ho–Kalman) would need
    common poles, which independent per-coupling fits do not have.

    References
    ----------
    T. Perez and T. I. Fossen (2009), "A Matlab toolbox for parametric identification of
    radiation-force models of ships and offshore structures", Modeling, Identification and
    Control 30(1):1-15.

    Examples
    --------
    >>> import numpy as np
    >>> import cummins
    >>> hydro = cummins.read_hydro(cummins.examples.path("semisub"))
    >>> fit = cummins.fit_radiation(hydro, couplings=[("Heave", "Heave"), ("Pitch", "Pitch")],
    ...                             order=6, workers=1)
    >>> rad = cummins.radiation_model(fit)
    >>> rad.n_states, [m.shape for m in (rad.A, rad.B, rad.C, rad.D)]
    (12, [(12, 12), (12, 6), (6, 12), (6, 6)])
    >>> w = np.array([0.2, 0.5, 1.0])
    >>> K = rad.frequency_response(w)  # (ω, influenced DOF, radiating DOF)
    >>> bool(np.allclose(K[:, 2, 2], fit.couplings["Heave", "Heave"].frequency_response(w)))
    True
    """
    if not isinstance(fit, RadiationFit):
        raise ModelError(f"radiation_model: expected a RadiationFit, got {type(fit).__name__}")
    dofs = list(fit.dofs)
    index = {d: k for k, d in enumerate(dofs)}
    wanted = _wanted_couplings(fit, couplings, index)
    nd = len(dofs)
    A_blocks: list[np.ndarray] = []
    B_rows: list[np.ndarray] = []
    outputs: list[tuple[str, int, int, np.ndarray]] = []  # (influenced, start, stop, C row)
    state_dof: list[int] = []
    blocks: dict[tuple[str, str], tuple[int, int]] = {}
    shared: list[list[str]] = []
    composite: dict[str, list[list[int]]] = {}
    n = 0
    column_parts: list[tuple[np.ndarray, np.ndarray, int, int]] = []
    current_col = None
    for i, j in wanted:
        cf = fit.get(i, j)
        assert cf is not None  # checked above
        if j != current_col:
            column_parts = []
            current_col = j
        if cf.D.size and np.any(cf.D != 0):
            raise ModelError(
                f"coupling ({i}, {j}) has D != 0; fluid-memory models have relative degree 1"
            )
        ranges = []
        for a0, a1 in _pieces(cf):
            Ab, Bb, Cb = cf.A[a0:a1, a0:a1], cf.B[a0:a1], cf.C[:, a0:a1]
            reuse = next(
                (
                    (s0, s1)
                    for (Ap, Bp, s0, s1) in column_parts
                    if Ap.shape == Ab.shape and np.array_equal(Ap, Ab) and np.array_equal(Bp, Bb)
                ),
                None,
            )
            if reuse is not None:
                s0, s1 = reuse
                outputs.append((i, s0, s1, Cb))
                ranges.append([s0, s1])
                if a0 == 0:
                    shared.append([i, j])
                continue
            k = Ab.shape[0]
            s0, s1 = n, n + k
            A_blocks.append(Ab)
            Bfull = np.zeros((k, nd))
            Bfull[:, index[j]] = Bb[:, 0]
            B_rows.append(Bfull)
            outputs.append((i, s0, s1, Cb))
            state_dof.extend([index[j]] * k)
            column_parts.append((Ab, Bb, s0, s1))
            ranges.append([s0, s1])
            n = s1
        blocks[(i, j)] = (ranges[0][0], ranges[0][1])
        if len(ranges) > 1:
            composite[f"{i},{j}"] = ranges
    A, B, C = _stacked(A_blocks, B_rows, outputs, index, n)
    per_dof = np.bincount(np.asarray(state_dof, dtype=int), minlength=nd)
    info = ModelInfo(
        n_states=int(n), states_per_dof=[int(x) for x in per_dof], n_couplings=len(wanted),
        shared=shared, composite=composite, symmetric_fit=bool(fit.symmetric),
    )
    return RadiationModel(A=A, B=B, C=C, D=np.zeros((nd, nd)), dofs=tuple(dofs),
                          state_dof=np.asarray(state_dof, dtype=int), blocks=blocks,
                          passive=None, info=info)


def _wanted_couplings(fit: RadiationFit, couplings: Sequence[tuple[str, str]] | None,
                      index: dict[str, int]) -> list[tuple[str, str]]:
    """The couplings :func:`radiation_model` realises, checked, in its state order: by
    radiating DOF (column), a coupling that reuses other couplings' states of its column
    after them, by influenced DOF inside the column."""
    dofs = list(fit.dofs)
    if couplings is None:
        wanted = [(i, j) for j in dofs for i in dofs if fit.get(i, j) is not None]
    else:
        wanted = []
        for pair in couplings:
            try:
                i, j = (str(x) for x in pair)
            except (TypeError, ValueError) as exc:
                raise ModelError(
                    f"couplings: expected (influenced, radiating) pairs, got {pair!r}"
                ) from exc
            if i not in index or j not in index:
                raise ModelError(f"couplings: {pair} names a DOF outside {tuple(dofs)}")
            if fit.get(i, j) is None:
                raise ModelError(
                    f"couplings: no fit for ({i}, {j}); "
                    f"fitted couplings are {sorted(fit.couplings)}"
                )
            wanted.append((i, j))
        wanted = list(dict.fromkeys(wanted))
    # group by radiating DOF (column), DOF order, influenced DOF order inside the column; a
    # coupling that reuses other couplings' states of its column comes after them
    wanted.sort(key=lambda p: (index[p[1]], bool(_pieces(fit.get(*p))[1:]), index[p[0]]))
    return wanted


def _stacked(A_blocks: list[np.ndarray], B_rows: list[np.ndarray],
             outputs: list[tuple[str, int, int, np.ndarray]], index: dict[str, int], n: int,
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of :func:`radiation_model`: A block diagonal, B's rows stacked, each output
    row's C added at its state range."""
    nd = len(index)
    A = scipy.linalg.block_diag(*A_blocks) if A_blocks else np.zeros((0, 0))
    B = np.vstack(B_rows) if B_rows else np.zeros((0, nd))
    C = np.zeros((nd, n))
    for i, s0, s1, Cb in outputs:
        C[index[i], s0:s1] += Cb[0]
    return A, B, C


def as_radiation_model(obj: Any) -> RadiationModel:
    """The MIMO fluid-memory model held by or built from ``obj``.

    Parameters
    ----------
    obj
        A :class:`RadiationModel` (returned as is), a :class:`CumminsModel` (its
        ``radiation``) or a :class:`RadiationFit` (assembled with :func:`radiation_model`,
        states grouped by radiating DOF).
    """
    if isinstance(obj, RadiationModel):
        return obj
    if isinstance(obj, CumminsModel):
        return obj.radiation
    if isinstance(obj, RadiationFit):
        return radiation_model(obj)
    raise ModelError(
        f"expected a RadiationFit, RadiationModel or CumminsModel, got {type(obj).__name__}"
    )
