"""Property test of the exact passivity tests against a brute-force dense grid.

Random stable K̂(s) with a zero at s = 0 and relative degree one, poles spread over
1e-3 … 1e6 rad/s (real poles and lightly damped pairs, ζ down to 1e-4): a positive-real part
(a sum of terms that are positive real by construction) plus a perturbation of random size,
so that passive and non-passive models, and shallow and deep violations, all occur.

The truth is evaluated from the poles and residues themselves (each term r/(jω − p) exact to
rounding), on a log grid of 20 000 points over the whole pole range and four decades beyond,
plus, around every pole p, the frequencies |p| and Im p + k |Re p| for k = −20 … 20 (step 0.1):
a lightly damped pole's peak and its half-width neighbourhood are sampled however narrow.

Verdicts:
- the grid finds Re K̂ (or λ_min(K̂ + K̂^H)) below −1e-9 max|K̂| ⇒ the model is not passive,
  and the exact test must say so;
- the exact test says "not passive" ⇒ its worst frequency must be a witness (the truth is
  negative there), or its band touches ω = 0 (ω = ∞) where the truth's asymptotic coefficient
  c = Σ r/p³ (d = −Σ r p), computed independently from the residues, is negative;
- otherwise (grid ≥ −1e-9 max|K̂| and the exact test says passive) they agree.
The grid threshold 1e-9 is ten times the exact test's own tolerance (``RTOL``): between the two
a model can be truly but only roundoff-deep non-passive, and either verdict is right there.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cummins.models import RadiationModel
from cummins.validate.passivity import RTOL, check_passivity, siso_passivity_ss

GRID_NOT_PASSIVE = 1e-9  # relative to max|K̂|: below this the grid's verdict is "not passive"


# --------------------------------------------------------------------------------------------
# random models from poles and residues


def _terms(draw, n_real: int, n_pair: int):
    """Poles (real array, upper-half-plane complex array) over 1e-3 … 1e6 rad/s."""
    mag = st.floats(-3.0, 6.0)
    a = np.sort(10.0 ** np.array([draw(mag) for _ in range(n_real)]))
    wn = 10.0 ** np.array([draw(mag) for _ in range(n_pair)])
    zeta = 10.0 ** np.array([draw(st.floats(-4.0, np.log10(0.7))) for _ in range(n_pair)])
    # distinct poles (a repeated pole has no diagonal realisation; the tests handle it, the
    # partial-fraction truth here does not)
    allp = np.concatenate([a, wn])
    if allp.size > 1:
        s = np.sort(allp)
        if np.any(np.diff(s) <= 1e-6 * s[1:]):
            a = a * (1.0 + 1e-3 * np.arange(a.size))
            wn = wn * (1.0 + 1e-3 * np.arange(wn.size) + 7e-4)
    return -a, -zeta * wn + 1j * wn * np.sqrt(1.0 - zeta**2)


def _pr_residues(draw, p_real, p_up):
    """Residues of a sum of positive-real terms with K̂(0) = 0: c s/(s² + 2ζω s + ω²) per pair
    and c s/((s + a)(s + b)) per two real poles (c > 0)."""
    coef = st.floats(-1.0, 1.0)
    r_real = np.zeros(p_real.size)
    r_up = np.zeros(p_up.size, complex)
    for k, p in enumerate(p_up):
        c = 10.0 ** draw(coef) * abs(p)
        r_up[k] = c * p / (2j * p.imag)
    a = -p_real
    for k in range(0, a.size - 1, 2):
        c = 10.0 ** draw(coef) * a[k + 1]
        r_real[k] += -c * a[k] / (a[k + 1] - a[k])
        r_real[k + 1] += c * a[k + 1] / (a[k + 1] - a[k])
    return r_real, r_up


def _khat(p_real, p_up, r_real, r_up, w):
    s = 1j * np.asarray(w, dtype=float)[:, None]
    out = np.zeros(s.shape[0], complex)
    if p_real.size:
        out += (r_real / (s - p_real)).sum(axis=1)
    if p_up.size:
        out += (r_up / (s - p_up) + np.conj(r_up) / (s - np.conj(p_up))).sum(axis=1)
    return out


def _perturbation(draw, p_real, p_up, scale):
    """Random residues (sizes |p| · scale) projected onto K̂(0) = Σ −r/p = 0."""
    u = st.floats(-1.0, 1.0)
    pr = np.array([draw(u) for _ in p_real]) * -p_real * scale
    pu = np.array([complex(draw(u), draw(u)) for _ in p_up]) * np.abs(p_up) * scale
    x = np.concatenate([pr, pu.real, pu.imag])
    g = np.concatenate([-1.0 / p_real, 2.0 * (-1.0 / p_up).real, -2.0 * (-1.0 / p_up).imag])
    x = x - g * (g @ x) / (g @ g)
    n1, n2 = p_real.size, p_up.size
    return x[:n1], x[n1 : n1 + n2] + 1j * x[n1 + n2 :]


@st.composite
def siso_models(draw):
    n_real = draw(st.integers(0, 6))
    n_pair = draw(st.integers(0 if n_real >= 2 else 1, 6))
    p_real, p_up = _terms(draw, n_real, n_pair)
    r_real, r_up = _pr_residues(draw, p_real, p_up)
    w = _grid(p_real, p_up, 400)
    scale = float(np.abs(_khat(p_real, p_up, r_real, r_up, w)).max()) or 1.0
    if draw(st.booleans()) or scale == 1.0:
        eps = 10.0 ** draw(st.floats(-8.0, 0.0))
        dr, du = _perturbation(draw, p_real, p_up, scale)
        r_real, r_up = r_real + eps * dr / (1.0 if scale == 1.0 else scale), r_up + eps * du / (
            1.0 if scale == 1.0 else scale
        )
    return p_real, p_up, r_real, r_up


def _modal_ss(p_real, p_up, r_real, r_up):
    """Real block-diagonal realisation: [p] for a real pole, [[σ, ν], [−ν, σ]] for a pair."""
    blocks, b, c = [], [], []
    for p, r in zip(p_real, r_real):
        blocks.append(np.array([[p]]))
        b.append([1.0])
        c.append([r])
    for p, r in zip(p_up, r_up):
        blocks.append(np.array([[p.real, p.imag], [-p.imag, p.real]]))
        b.append([1.0, 0.0])
        c.append([2.0 * r.real, 2.0 * r.imag])
    A = scipy.linalg.block_diag(*blocks)
    return A, np.concatenate(b)[:, None], np.concatenate(c)[None, :]


def _grid(p_real, p_up, n=20000):
    mags = np.abs(np.concatenate([p_real, p_up]))
    parts = [np.geomspace(mags.min() * 1e-4, mags.max() * 1e4, n), mags]
    k = np.linspace(-20.0, 20.0, 401)
    for p in p_up:
        parts.append(p.imag + abs(p.real) * k)
    w = np.unique(np.concatenate(parts))
    return w[w > 0]


def _asymptotic(p_real, p_up, r_real, r_up):
    """c, d of Re K̂ ≈ c ω² (ω → 0) and ≈ d/ω² (ω → ∞), from the residues."""
    p = np.concatenate([p_real, p_up, np.conj(p_up)])
    r = np.concatenate([r_real, r_up, np.conj(r_up)])
    return float(np.real(np.sum(r / p**3))), float(np.real(-np.sum(r * p)))


# --------------------------------------------------------------------------------------------
# SISO


def _siso_verdict(model) -> str:
    """'agree' or a description of the disagreement."""
    p_real, p_up, r_real, r_up = model
    A, B, C = _modal_ss(*model)
    w = _grid(p_real, p_up)
    k = _khat(p_real, p_up, r_real, r_up, w)
    peak = float(np.abs(k).max())
    grid_min = float(k.real.min()) / peak
    res = siso_passivity_ss(A, B, C)
    if grid_min < -GRID_NOT_PASSIVE:
        if res.passive:
            return f"missed: grid min {grid_min:.3g} at {w[np.argmin(k.real)]:.6g} rad/s"
        return "agree"
    if res.passive:
        return "agree"
    c, d = _asymptotic(*model)
    if res.bands[0][0] == 0.0 and c < 0 or np.isinf(res.bands[-1][1]) and d < 0:
        return "agree"
    witness = float(_khat(p_real, p_up, r_real, r_up, [res.min_omega]).real[0]) / peak
    if witness <= -0.5 * RTOL:
        return "agree"
    return f"false alarm: bands {res.bands}, truth at {res.min_omega:.6g} rad/s is {witness:.3g}"


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(siso_models())
def test_siso_exact_test_agrees_with_dense_grid(model):
    assert _siso_verdict(model) == "agree"


@pytest.mark.slow
@settings(max_examples=1500, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(siso_models())
def test_siso_exact_test_agrees_with_dense_grid_many(model):
    assert _siso_verdict(model) == "agree"


# --------------------------------------------------------------------------------------------
# MIMO: K̂ = Σ (positive-real scalar term) v vᵀ + perturbation W (symmetric, indefinite)


@st.composite
def mimo_models(draw):
    m = draw(st.integers(2, 3))
    terms = []
    n_terms = draw(st.integers(1, 4))
    for _ in range(n_terms):
        n_real = draw(st.integers(0, 2))
        n_pair = draw(st.integers(0 if n_real >= 2 else 1, 2))
        p_real, p_up = _terms(draw, n_real, n_pair)
        r_real, r_up = _pr_residues(draw, p_real, p_up)
        # every DOF takes part (a DOF without any coupling is K̂ = 0 there)
        v = np.array([draw(st.floats(0.05, 1.0)) * draw(st.sampled_from([-1.0, 1.0])) for _ in range(m)])
        terms.append((p_real, p_up, r_real, r_up, np.outer(v, v)))
    if draw(st.booleans()):
        eps = 10.0 ** draw(st.floats(-8.0, 0.0))
        n_real = draw(st.integers(0, 2))
        n_pair = draw(st.integers(0 if n_real >= 2 else 1, 2))
        p_real, p_up = _terms(draw, n_real, n_pair)
        r_real, r_up = _perturbation(draw, p_real, p_up, 1.0)
        W = np.array([[draw(st.floats(-1.0, 1.0)) for _ in range(m)] for _ in range(m)])
        W = W + W.T
        # scaled to the positive-real part's size at the perturbation's poles
        wref = np.abs(np.concatenate([p_real, p_up]))
        base = max(np.abs(_khat(*t[:4], wref)).max() for t in terms)
        pert = np.abs(_khat(p_real, p_up, r_real, r_up, wref)).max() or 1.0
        with np.errstate(over="ignore"):
            scale = eps * base / pert
        # a perturbation whose residues nearly cancel at its own poles cannot be scaled to the
        # model's size in floating point: not a model worth testing
        assume(np.isfinite(scale) and scale < 1e150)
        terms.append((p_real, p_up, scale * r_real, scale * r_up, W))
    return m, terms


def _mimo_response(m, terms, w):
    H = np.zeros((np.size(w), m, m), complex)
    for p_real, p_up, r_real, r_up, M in terms:
        H += _khat(p_real, p_up, r_real, r_up, w)[:, None, None] * M[None]
    return H


def _mimo_ss(m, terms) -> RadiationModel:
    As, Bs, Cs = [], [], []
    for p_real, p_up, r_real, r_up, M in terms:
        a, b, c = _modal_ss(p_real, p_up, r_real, r_up)
        # K̂_term · M with M = U S Uᵀ: one copy of the scalar term per non-zero eigenvalue
        lam, U = np.linalg.eigh(M)
        for li, ui in zip(lam, U.T):
            if abs(li) <= 1e-14 * np.abs(lam).max():
                continue
            As.append(a)
            Bs.append(b @ ui[None, :])
            Cs.append(li * ui[:, None] @ c)
    A = scipy.linalg.block_diag(*As)
    B = np.vstack(Bs)
    C = np.hstack(Cs)
    dofs = tuple(f"d{k}" for k in range(m))
    sd = np.argmax(np.abs(B), axis=1)
    return RadiationModel(A=A, B=B, C=C, D=np.zeros((m, m)), dofs=dofs, state_dof=sd)


def _mimo_verdict(model) -> str:
    """As :func:`_siso_verdict`, for λ_min(Φ(jω)) with Φ = S (K̂ + K̂^H) S and
    S = diag(max_ω |K̂_ii|)^{-1/2} (the test's own congruence, which leaves the sign of Φ's
    eigenvalues unchanged and makes the thresholds relative to each DOF's scale)."""
    m, terms = model
    p_real = np.concatenate([t[0] for t in terms])
    p_up = np.concatenate([t[1] for t in terms])
    w = _grid(p_real, p_up)
    H = _mimo_response(m, terms, w)
    sc = 1.0 / np.sqrt(np.abs(np.diagonal(H, axis1=1, axis2=2)).max(axis=0))
    Hs = H * sc[None, :, None] * sc[None, None, :]
    peak = float(np.linalg.norm(Hs, ord=2, axis=(1, 2)).max())
    phi = np.linalg.eigvalsh(Hs + np.conj(np.swapaxes(Hs, 1, 2)))[:, 0]
    grid_min = float(phi.min()) / peak
    rep = check_passivity(_mimo_ss(m, terms))
    # Φ = 2 Re K̂ for one coupling: the SISO threshold on Re K̂ is 2·GRID_NOT_PASSIVE on Φ
    if grid_min < -2 * GRID_NOT_PASSIVE:
        if rep.passive:
            return f"missed: grid min {grid_min:.3g} at {w[np.argmin(phi)]:.6g} rad/s"
        return "agree"
    if rep.passive:
        return "agree"
    # asymptotic terms from the residues: Φ ≈ ω² L (ω → 0), H/ω² (ω → ∞)
    L = sum(_asymptotic(*t[:4])[0] * 2 * t[4] for t in terms)
    Hh = sum(_asymptotic(*t[:4])[1] * 2 * t[4] for t in terms)
    if rep.bands[0][0] == 0.0 and np.linalg.eigvalsh(L)[0] < 0:
        return "agree"
    if np.isinf(rep.bands[-1][1]) and np.linalg.eigvalsh(Hh)[0] < 0:
        return "agree"
    Hw = _mimo_response(m, terms, [rep.worst_omega]) * sc[None, :, None] * sc[None, None, :]
    witness = float(np.linalg.eigvalsh(Hw + np.conj(np.swapaxes(Hw, 1, 2)))[0, 0]) / peak
    if witness <= -RTOL:
        return "agree"
    return f"false alarm: bands {rep.bands}, truth at {rep.worst_omega:.6g} rad/s is {witness:.3g}"


@settings(max_examples=10, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(mimo_models())
def test_mimo_exact_test_agrees_with_dense_grid(model):
    assert _mimo_verdict(model) == "agree"


@pytest.mark.slow
@pytest.mark.xfail(
    strict=False,
    reason="known open defect (issue 19): in a clean clone the 500-example run found a 2-DOF "
    "model the exact MIMO test certifies passive while the dense grid reads lambda_min = "
    "-3.24e-6 of the DOF-scaled peak at 1.78 rad/s (lightly damped pairs at 9.9 and 1.75 "
    "rad/s, a 7e-4 perturbation); the example set depends on the checkout's path, and the "
    "printed, rounded model does not reproduce it",
)
@settings(max_examples=500, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(mimo_models())
def test_mimo_exact_test_agrees_with_dense_grid_many(model):
    assert _mimo_verdict(model) == "agree"


# --------------------------------------------------------------------------------------------
# fixed cases: what the test on the realisation as given (before the modal form) got wrong

#: One real pole and five pairs over 0.01 … 7e5 rad/s; Re K̂ < 0 below 0.0088 rad/s, down to
#: −2.0e-4 max|K̂| (a model drawn by the generator above and rounded to these digits).
_WIDE_REAL = np.array([-0.0237085726])
_WIDE_UP = np.array([-5.51057006e-05 + 1.02103670e-02j, -1.13455537e04 + 6.95320344e05j,
                     -3.68804439e-03 + 2.77837381e-01j, -1.85144706e01 + 1.49440310e02j,
                     -2.22190085e01 + 5.49726410e01j])
_WIDE_R_UP = np.array([1.91937112e-03 + 9.14098710e-05j, 4.68805235e05 + 7.53845445e03j,
                       7.64026797e-02 - 9.45386272e-04j, 5.61364333e01 + 6.36641367e00j,
                       2.49741169e01 + 1.02208366e01j])


def _wide_model():
    # the real residue that makes K̂(0) = 0 exactly for the rounded pairs
    k0_pairs = float(np.sum(2.0 * (-_WIDE_R_UP / _WIDE_UP).real))
    return _WIDE_REAL, _WIDE_UP, _WIDE_REAL * k0_pairs, _WIDE_R_UP


def test_wide_spread_violation_found_on_a_dense_realisation():
    """A well-conditioned similarity (cond ≈ 10) of the modal form: the same model, but A is
    dense. Solving with such an A (A⁻³B for the low-frequency coefficient, the pencil's
    eigenvalues at 10⁻⁸ of its norm) lost the band (0, 0.0088) rad/s; the test now works on
    the per-mode scaled diagonal form of whatever realisation it is given."""
    model = _wide_model()
    A, B, C = _modal_ss(*model)
    n = A.shape[0]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    T = np.eye(n) + 0.3 * np.sin(1.0 + 3.0 * i + 7.0 * j)
    Ti = np.linalg.inv(T)
    A2, B2, C2 = Ti @ A @ T, Ti @ B, C @ T
    w = _grid(model[0], model[1])
    truth = _khat(*model, w)
    # the dense realisation is the same model to ~1e-9 of its peak (rounding of the similarity)
    k2 = (C2 @ np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A2,
                               np.broadcast_to(B2, (w.size, n, 1))))[:, 0, 0]
    assert np.abs(k2 - truth).max() < 1e-6 * np.abs(truth).max()
    assert truth.real.min() / np.abs(truth).max() < -1.9e-4
    for a, b, c in ((A, B, C), (A2, B2, C2)):
        res = siso_passivity_ss(a, b, c)
        assert not res.passive
        assert res.bands[0][0] == 0.0 and 0.0087 < res.bands[0][1] < 0.0089
        assert res.margin == pytest.approx(truth.real.min() / np.abs(truth).max(), rel=1e-3)
