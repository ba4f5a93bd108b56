"""K(jω) (10), K(t) (9) with the exact piecewise-linear quadrature and the tail (29), K̂(t)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from cummins import build_hydro
from cummins.errors import HydroDataError, ModelError
from cummins.kernels import (
    impulse_response,
    kernel_frequency_response,
    kernel_response,
    retardation_function,
    retardation_weights,
    tail_coefficient,
)
from cummins.models import CouplingFit
from cummins.realize import realize


def test_kernel_response_of_one_coupling_and_of_the_matrix():
    # K(jω) = B + jω(A − A∞) (10) by hand: ω = 1, 2; A − A∞ = 1, 0.5 -> jω(A − A∞) = j, j
    K = kernel_response(np.array([1.0, 2.0]), np.array([3.0, 2.5]), np.array([0.5, 0.25]), 2.0)
    assert K.real.tolist() == [0.5, 0.25] and K.imag.tolist() == [1.0, 1.0]
    # the matrix form is the coupling form entry by entry (ω along the first axis, A∞ per entry)
    rng = np.random.default_rng(0)
    w, A, B, ainf = rng.random(7), rng.random((7, 2, 3)), rng.random((7, 2, 3)), rng.random((2, 3))
    Km = kernel_response(w, A, B, ainf)
    assert Km.shape == (7, 2, 3)
    for i in range(2):
        for j in range(3):
            one = kernel_response(w, A[:, i, j], B[:, i, j], ainf[i, j])
            assert np.array_equal(Km[:, i, j], one)


def coupling(num, den, i="Heave", j="Heave"):
    A, B, C, D = realize(num, den)
    return CouplingFit(
        influenced_dof=i, radiating_dof=j, order=len(den) - 1, num=num, den=den,
        A=A, B=B, C=C, D=D, stable=True, passive=None, metrics={}, band=(0.1, 1.0),
        omega=np.linspace(0.1, 1.0, 5),
    )


def rational(num, den, w):
    s = 1j * np.asarray(w)
    return np.polyval(num, s) / np.polyval(den, s)


# K̂(s) = a s / (s² + 2ζ w0 s + w0²): positive real, zero at 0, relative degree 1
NUM = np.array([2.0e5, 0.0])
DEN = np.array([1.0, 2 * 0.3 * 0.9, 0.81])


def test_kernel_frequency_response_is_eq_10():
    w = np.linspace(0.1, 2.0, 20)
    K = rational(NUM, DEN, w)
    ainf = 5.0e4
    ds = build_hydro(w, (np.imag(K) / w + ainf)[:, None, None], np.real(K)[:, None, None],
                     ["Heave"], added_mass_inf=[[ainf]])
    Kd = kernel_frequency_response(ds)
    assert Kd.dims == ("omega", "influenced_dof", "radiating_dof")
    np.testing.assert_allclose(Kd.values[:, 0, 0], K, rtol=1e-12)


def test_kernel_frequency_response_without_ainf_names_the_argument():
    w = np.linspace(0.1, 2.0, 5)
    ds = build_hydro(w, np.ones((5, 1, 1)), np.ones((5, 1, 1)), ["Heave"])
    with pytest.raises(HydroDataError, match="added_mass_inf="):
        kernel_frequency_response(ds)
    K = kernel_frequency_response(ds, added_mass_inf=[[0.5]])
    np.testing.assert_allclose(K.values[:, 0, 0], 1 + 0.5j * w)


def test_quadrature_exact_for_piecewise_linear_damping():
    # known truth: the integral of the linear interpolant, by adaptive quadrature per segment
    w = np.array([0.1, 0.3, 0.35, 0.9, 1.5])
    B = np.array([1.0, 3.0, 2.5, -1.0, 0.5])
    nodes = np.r_[0.0, w]
    vals = np.r_[0.0, B]
    t = np.array([0.0, 1e-6, 0.01, 1.0, 7.3, 50.0])
    K = retardation_function((w, B), t)
    for tk, k in zip(t, K, strict=True):
        ref = sum(
            scipy.integrate.quad(lambda x, tk=tk: np.interp(x, nodes, vals) * np.cos(x * tk), a, b,
                                 epsabs=1e-14, epsrel=1e-13)[0]
            for a, b in zip(nodes[:-1], nodes[1:], strict=True)
        ) * 2 / np.pi
        assert k == pytest.approx(ref, abs=1e-13)  # quad's own accuracy
    # without the prepended B(0) = 0 the segment [0, 0.1] is left out
    K0 = retardation_function((w, B), t, zero_start=False)
    assert K0[0] == pytest.approx(K[0] - 2 / np.pi * 0.5 * 0.1 * 1.0, abs=1e-13)


def test_weights_are_even_in_time_and_linear():
    w = np.linspace(0.0, 3.0, 31)
    t = np.linspace(0, 20, 9)
    np.testing.assert_allclose(retardation_weights(w, t), retardation_weights(w, -t))
    rng = np.random.default_rng(1)
    B1, B2 = rng.normal(size=(2, 31))
    K = retardation_function((w, np.c_[B1, B2]), t)
    both = retardation_function((w, B1 + 2 * B2), t)
    np.testing.assert_allclose(K[:, 0] + 2 * K[:, 1], both, atol=1e-12)


def test_tail_is_closed_form_of_beta_over_omega_squared():
    # B = β/ω² exactly on the data: the tail fit recovers β and K(t) = (2/π)∫_{ω0}^∞ β/ω² cos(ωt)
    beta = 3.0
    w = np.linspace(1.0, 2.0, 41)
    B = beta / w**2
    assert tail_coefficient(w, B) == pytest.approx(beta, rel=1e-12)
    t = np.array([0.0, 0.5, 3.0, 11.0])
    K = retardation_function((w, B), t, tail=True, zero_start=False)
    for tk, k in zip(t, K, strict=True):
        if tk == 0:
            ref = beta / 1.0
        else:
            ref = scipy.integrate.quad(lambda x: beta / x**2, 1.0, np.inf, weight="cos", wvar=tk)[0]
        # data part: piecewise-linear interpolation of β/ω² on a 0.025 grid, error ≲ h²/8 |B''|
        assert k == pytest.approx(2 / np.pi * ref, abs=2e-4)


def test_tail_reduces_the_truncation_distortion_of_section_7():
    # known truth: K(t) of a rational K̂(s) is its impulse response; B(ω) = Re K̂(jω) cut at Ω
    w = np.linspace(0.01, 6.0, 600)
    B = np.real(rational(NUM, DEN, w))
    t = np.linspace(0, 30, 301)
    exact = impulse_response(coupling(NUM, DEN), t)
    plain = retardation_function((w, B), t)
    tailed = retardation_function((w, B), t, tail=True)
    e_plain = np.abs(plain - exact).max() / np.abs(exact).max()
    e_tail = np.abs(tailed - exact).max() / np.abs(exact).max()
    assert e_tail < 0.2 * e_plain
    assert e_tail < 2e-3  # remaining: ω⁻⁴ term of (29) and the grid


def test_retardation_function_dataset_form():
    w = np.linspace(0.05, 4.0, 80)
    K = rational(NUM, DEN, w)
    ds = build_hydro(w, (np.imag(K) / w)[:, None, None], np.real(K)[:, None, None], ["Heave"],
                     added_mass_inf=[[0.0]])
    da = retardation_function(ds, np.arange(5.0), tail=True)
    assert da.dims == ("time", "influenced_dof", "radiating_dof")
    assert da.attrs["tail"] == 1 and len(da.attrs["tail_beta"]) == 1


def test_bad_inputs():
    with pytest.raises(HydroDataError, match="strictly increasing"):
        retardation_function(([1.0, 0.5], [1.0, 2.0]), [0.0])
    with pytest.raises(HydroDataError, match="tuple"):
        retardation_function(3.0, [0.0])
    with pytest.raises(ModelError, match="t must"):
        impulse_response(coupling(NUM, DEN), [-1.0])


def test_impulse_response_matches_scipy():
    num = np.array([1.0, 3.0, 2.0, 0.0])
    den = np.array([1.0, 2.0, 5.0, 3.0, 1.5])
    t = np.linspace(0, 20, 201)
    _, ref = scipy.signal.impulse((num, den), T=t)
    got = impulse_response(coupling(num, den), t)
    np.testing.assert_allclose(got, ref, atol=1e-10 * np.abs(ref).max())


def test_impulse_response_defective_matrix_uses_expm():
    # K̂ = s/(s+1)² = 1/(s+1) − 1/(s+1)²: K̂(t) = (1 − t) e^{−t}; repeated pole, Jordan block
    num, den = np.array([1.0, 0.0]), np.array([1.0, 2.0, 1.0])
    t = np.linspace(0, 10, 51)
    got = impulse_response(coupling(num, den), t)
    np.testing.assert_allclose(got, (1 - t) * np.exp(-t), atol=1e-12)


def test_compare_kernels_on_a_fit_of_the_cylinder(data_dir):
    import cummins
    from cummins.kernels import compare_kernels

    h = cummins.read_hydro(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    fit = cummins.fit_radiation(h)
    t = np.arange(0, 40, 0.05)
    ds = compare_kernels(fit, h, t, tail=True)
    assert set(ds) == {"K", "K_hat", "relerr"}
    # a 0.6 % relerrK fit (on K(jω)) reproduces K(t) to about the same (measured 0.73 % with
    # the tail, 0.68 % without): what is left is the window of the 4 rad/s band (27) and the
    # fit's behaviour beyond it
    rel = float(ds.relerr.sel(influenced_dof="Heave", radiating_dof="Heave"))
    assert rel < 0.02
    plain = compare_kernels(fit, h, t, tail=False)
    assert float(plain.relerr.sel(influenced_dof="Heave", radiating_dof="Heave")) > 0


def test_tail_fit_of_data_with_fewer_frequencies_than_tail_points():
    # a HAMS run with two wave frequencies: the default tail fit takes the points there are
    # (before, every fit of such data stopped on "tail points must be between 1 and 2, got 3");
    # an explicit count beyond the data is still an error
    from cummins.errors import HydroDataError
    from cummins.kernels import TAIL_POINTS, retardation_function, tail_coefficient

    w = np.array([0.75, 1.5])
    B = np.array([0.158, 0.214])
    assert TAIL_POINTS > w.size
    beta = tail_coefficient(w, B)
    x = w**-2.0
    assert beta == pytest.approx((x @ B) / (x @ x), rel=1e-12)  # least squares over both
    K = retardation_function((w, B), np.linspace(0.0, 5.0, 11), tail=True)
    assert np.all(np.isfinite(K))
    with pytest.raises(HydroDataError, match="tail points"):
        tail_coefficient(w, B, points=3)


def test_impulse_response_of_an_ill_conditioned_realisation():
    # 24 poles 0.05 rad/s apart in a companion realisation: its eigenvector matrix has
    # cond ~ 5e12, so K̂(t) = C e^{At} B is not taken from the eigendecomposition, and e^{At}
    # itself at late t was off by e^{‖A‖t} (3e24 × the peak here; the IEA semi's sway at
    # order 30 read 6e19 at t = 118 s). The modal realisation of the same num/den has a
    # well-conditioned V; the two agree to the companion's rounding, about ε·cond(V) ~ 1e-3
    # of the peak at most (measured 1.3e-4); 1 % holds that with margin
    from cummins.realize import _modal

    wk = 1.0 + 0.05 * np.arange(12)
    p = np.concatenate([-0.01 * wk + 1j * wk, -0.01 * wk - 1j * wk])
    den = np.real(np.poly(p))
    num = np.random.default_rng(0).normal(size=24)
    n = den.size - 1
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = num[None, :].copy()
    assert np.linalg.cond(np.linalg.eig(A)[1]) > 1e8  # the path under test
    t = np.linspace(0.0, 300.0, 3001)
    k_comp = impulse_response((A, B, C), t)[:, 0, 0]
    k_modal = impulse_response(_modal(num, den), t)[:, 0, 0]
    assert np.abs(k_comp - k_modal).max() <= 0.01 * np.abs(k_modal).max()
    # unsorted times give the same values at the same times
    perm = np.random.default_rng(1).permutation(t.size)
    assert np.allclose(impulse_response((A, B, C), t[perm])[:, 0, 0], k_comp[perm],
                       rtol=0, atol=1e-9 * np.abs(k_comp).max())
