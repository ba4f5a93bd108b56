"""One peak guard for every |K̂| bound: the order judge (core.peak_ratio), the compact MIMO fit
and ``cummins check`` all find a resonance a grid steps over.

The sharp case is the IEA 15 MW semi's heave–pitch of issue 19: a pole pair with ζ = 2.8e-5
at 3.97 rad/s peaking at 46.7 × the data's max|K| while GUARD_GRID read 1.18. Here the same
pair (ζ, ω₀ and peak) is added to a model of the bundled semisub, midway between two grid
points, where a grid alone cannot see it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import warnings

import numpy as np
import pytest

import cummins
from cummins.identify import compact
from cummins.identify.core import GUARD_FACTOR, peak_ratio
from cummins.lti import evaluate
from cummins.realize import realize
from cummins.validate.guard import GUARD_GRID, peak_response

#: The IEA heave–pitch pair of issue 19.
ZETA, PEAK = 2.8e-5, 46.7
_I = int(np.searchsorted(GUARD_GRID, 3.97))
#: ω₀ midway (in log) between the two GUARD_GRID points around 3.97 rad/s.
W0 = float(np.sqrt(GUARD_GRID[_I - 1] * GUARD_GRID[_I]))


def _pair(c: float) -> tuple[np.ndarray, np.ndarray]:
    """c s / (s² + 2ζω₀ s + ω₀²): zero at s = 0, relative degree 1, passive for c > 0; its
    real part at ω₀ is all of it, c/(2ζω₀), and its modulus peaks there (to O(ζ²))."""
    return np.array([c, 0.0]), np.array([1.0, 2.0 * ZETA * W0, W0**2])


def _pair_scale(kmax: float) -> float:
    """The c for which the pair alone peaks at PEAK × kmax."""
    return PEAK * kmax * 2.0 * ZETA * W0


@pytest.fixture(scope="module")
def semisub(data_dir):
    return cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")


# ------------------------------------------------------------------------------ the function


def test_peak_response_finds_the_sharp_pair_the_grid_misses():
    num, den = _pair(_pair_scale(1.0))
    grid = float(np.abs(evaluate(num, den, GUARD_GRID)).max())
    pk, where = peak_response(lambda w: evaluate(num, den, w), np.roots(den))
    assert grid < GUARD_FACTOR < PEAK  # what the grid alone reads: the spike is not seen
    # the exact peak of c s/Q at ω₀ is c/(2ζω₀) = PEAK; the local maximisation reads it to
    # ~1e-7 of ω (relative error (1e-7/ζ)²/2 ≈ 6e-6), never above it
    assert pk == pytest.approx(PEAK, rel=1e-5) and pk <= PEAK * (1 + 1e-12)
    assert where == pytest.approx(W0, rel=1e-6)


def test_peak_response_maximises_between_interfering_terms():
    """Two pairs 1.5 half-widths apart: the peak of their sum is at neither ν nor any offset
    of resonance_frequencies; the local maximisation finds it (brute force: 2e5 points across
    the two pairs, spacing 1e-5 σ, reading the peak to ~1e-10)."""
    sig, nu = 1e-3, 2.0
    p = np.array([complex(-sig, nu), complex(-sig, nu + 1.5 * sig)])
    p = np.concatenate([p, p.conj()])
    r = np.array([1.0, 0.6j, 1.0, -0.6j])

    def resp(w):
        return (r[None, :] / (1j * np.asarray(w)[:, None] - p[None, :])).sum(axis=1)

    dense = np.linspace(nu - 2 * sig, nu + 4 * sig, 200_001)
    true = float(np.abs(resp(dense)).max())
    coarse = float(np.abs(resp(np.concatenate([GUARD_GRID, [nu, nu + 1.5 * sig]]))).max())
    pk, _ = peak_response(resp, p)
    assert coarse < (1 - 1e-3) * true  # the listed points alone miss it
    assert pk == pytest.approx(true, rel=1e-8)


def test_peak_response_of_a_mimo_response_is_its_largest_entry():
    num, den = _pair(_pair_scale(1.0))

    def resp(w):
        k = evaluate(num, den, w)
        return np.stack([0.5 * k, k], axis=1)[:, :, None]  # (nω, 2, 1)

    pk, _ = peak_response(resp, np.roots(den))
    assert pk == pytest.approx(PEAK, rel=1e-5)


# ------------------------------------------------------------------------------ the callers


def _with_pair(c, kmax):
    """CouplingFit c plus the sharp pair (scaled to PEAK × kmax), realised again."""
    pn, pd = _pair(_pair_scale(kmax))
    num = np.polyadd(np.polymul(c.num, pd), np.polymul(pn, c.den))
    den = np.polymul(c.den, pd)
    A, B, C, D = realize(num, den)
    return dataclasses.replace(c, order=den.size - 1, num=num, den=den, A=A, B=B, C=C, D=D)


def _data_kmax(hydro, c):
    from cummins.kernels import kernel_frequency_response

    K = kernel_frequency_response(hydro).sel(influenced_dof=c.influenced_dof,
                                             radiating_dof=c.radiating_dof)
    return K.sel(omega=c.omega, method="nearest").values


def test_order_judge_guard_sees_the_pair(semisub):
    """core.peak_ratio (what judge_order and the fit's info use) on semisub heave plus the pair."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = cummins.fit_coupling(semisub, "Heave", "Heave", order=8)
    K = _data_kmax(semisub, c)
    kmax = float(np.abs(K).max())
    s = _with_pair(c, kmax)
    grid = float(np.abs(evaluate(s.num, s.den, GUARD_GRID)).max()) / kmax
    assert grid < GUARD_FACTOR  # the grid reads the model as usable
    # the pair sits far above semisub heave's band (≤ 1.4 rad/s), where c's own |K̂| is below
    # a tenth of kmax: the true peak is PEAK ± 0.1
    assert peak_ratio(s.num, s.den, K) == pytest.approx(PEAK, abs=0.1)


def test_compact_fit_guard_sees_the_pair(semisub, monkeypatch):
    """fit_compact at a given order, its group fit wrapped to add the pair to one coupling:
    the group's peak guard must fail (it judged |K̂| on GUARD_GRID only before)."""
    real = compact._fit_group
    seen = {}
    w = semisub["omega"].values
    ws = float(np.sqrt(w.min() * w.max()))  # fit_compact's frequency scale: s̃ = s/ws

    def with_pair(s, data, n, w_lo, w_hi, iterations):
        poles, res = real(s, data, n, w_lo, w_hi, iterations)
        assert np.abs(s).max() * ws == pytest.approx(w.max(), rel=1e-12)
        kmax = float(np.abs(data[0][1]).max())
        c = _pair_scale(kmax)
        a = complex(-ZETA * W0, W0 * np.sqrt(1 - ZETA**2)) / ws
        # residue of c s/Q at a in s̃ (K̂(s̃) = c (ws s̃)/(ws²(s̃ − a)(s̃ − ā))): r = c a/(ws (a − ā));
        # the basis pair u + v, j u − j v carries r = c1 − j c2
        r = c * a / (ws * (a - np.conj(a)))
        res = [np.concatenate([x, [r.real, -r.imag] if k == 0 else [0.0, 0.0]])
               for k, x in enumerate(res)]
        poles = np.concatenate([poles, [a]])
        kg = compact._basis(1j * GUARD_GRID / ws, poles) @ res[0]
        seen["grid"] = float(np.abs(kg).max()) / kmax
        seen["peak"] = compact._peak(poles, res[0], ws) / kmax
        return poles, res

    monkeypatch.setattr(compact, "_fit_group", with_pair)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = cummins.identify.fit_compact(semisub, order=8, dofs=["Heave"], warn_targets=False)
    (g,) = m.info["groups"]
    assert seen["grid"] < GUARD_FACTOR  # what the old grid-only guard read
    assert seen["peak"] == pytest.approx(PEAK, abs=0.1)
    assert g["peak_guard"] is False and g["targets_met"] is False
    assert m.info["frequency_scale"] == pytest.approx(ws, rel=1e-12)


def _run(argv):
    from cummins.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def test_cli_check_guard_sees_the_pair(semisub, data_dir, tmp_path):
    """`cummins check` on a semisub model whose heave coupling carries the pair: it must fail
    on the peak with the true ratio (it read the grid only before: below 1.1)."""
    src = data_dir / "mss" / "semisub" / "semisub.1"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = cummins.fit_radiation(semisub, passivity="diagonal",
                                    couplings=[("Heave", "Heave")], order=8)
    key = ("Heave", "Heave")
    c = fit.couplings[key]
    K = _data_kmax(semisub, c)
    kmax = float(np.abs(K).max())
    s = _with_pair(c, kmax)
    # the metrics stored in the file are those of the new model on the same data, so that only
    # the peak can fail
    s = dataclasses.replace(s, metrics={**c.metrics, "relerrK": float(
        np.linalg.norm(s.frequency_response(c.omega) - K) / np.linalg.norm(K))})
    bad = dataclasses.replace(fit, couplings={key: s})
    path = tmp_path / "sharp.nc"
    cummins.write_model(bad, path)
    code, out, err = _run(["check", path, "--data", src, "--no-mimo", "--json"])
    res = json.loads(out)
    (row,) = res["couplings"]
    assert code == 1, err
    assert row["data"]["peak_ratio"] == pytest.approx(PEAK, abs=0.1)
    assert res["failures"] == [f"Heave–Heave: max|K̂| = {row['data']['peak_ratio']:.3g} × "
                               f"max|K data| > 1.1"]
