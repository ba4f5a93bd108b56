"""The Cummins model in time: exact discretisation, direct convolution, waves, energy."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

import cummins
from cummins.errors import (
    DriftWarning,
    HydroDataError,
    HydroDataWarning,
    ModelError,
    PassivityWarning,
)
from cummins.hydro import nonzero_couplings
from cummins.kernels import impulse_response, kernel_frequency_response
from cummins.models import CouplingFit, RadiationFit, RadiationModel
from cummins.realize import radiation_model, realize
from cummins.timedomain import (
    DRIFT_BOUND,
    cummins_model,
    cummins_state_space,
    discretize,
    drift,
    free_decay,
    mechanical_energy,
    simulate,
    simulate_convolution,
    wave_excitation,
    wave_spectrum,
    write_motions,
)
from cummins.validate.response import force_to_motion_data

# ----------------------------------------------------------------------------- helpers


def coupling(i, j, num, den, passive=None):
    A, B, C, D = realize(num, den)
    return CouplingFit(
        influenced_dof=i, radiating_dof=j, order=len(den) - 1, num=np.asarray(num, float),
        den=np.asarray(den, float), A=A, B=B, C=C, D=D, stable=True, passive=passive,
        metrics={}, band=(0.1, 2.0), omega=np.linspace(0.1, 2.0, 5),
    )


def fit_all(hydro, *, target=1e-3, orders=range(4, 17)):
    """Per-coupling fits of the upper triangle with the identification core (cummins.identify).

    The lowest order with relerrK < target is kept; candidates whose |K̂| peaks above
    1.1 max|K| anywhere on the guard grid are rejected (DESIGN.md: such fits are unusable).
    """
    from cummins.identify.core import fit_rational, make_coupling_fit, peak_ratio

    K = kernel_frequency_response(hydro)
    w = hydro.omega.values
    dofs = [str(d) for d in hydro.influenced_dof.values]
    fits = {}
    for i, j in nonzero_couplings(hydro):
        if dofs.index(i) > dofs.index(j):
            continue
        k = K.sel(influenced_dof=i, radiating_dof=j).values
        sel = {"influenced_dof": i, "radiating_dof": j}
        best = None
        for n in orders:
            r = fit_rational(w, k, n)
            if peak_ratio(r.num, r.den, k) > 1.1:
                continue
            cf = make_coupling_fit(
                i, j, w, k, r.num, r.den,
                added_mass=hydro.added_mass.sel(sel).values,
                damping=hydro.radiation_damping.sel(sel).values,
                added_mass_inf=float(hydro.added_mass_inf.sel(sel)),
            )
            if best is None or cf.metrics["relerrK"] < best.metrics["relerrK"]:
                best = cf
            if cf.metrics["relerrK"] < target:
                break
        fits[(i, j)] = best
    ainf = hydro.added_mass_inf.values
    return RadiationFit(couplings=fits, dofs=tuple(dofs), added_mass_inf=ainf)


def read(path):
    with warnings.catch_warnings():
        # data-quality findings (e.g. the barge's 1-2 % B asymmetry) are the reader's business
        warnings.simplefilter("ignore", HydroDataWarning)
        return cummins.read_hydro(path)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def sdof_model(m=2.0, k=8.0, radiation=None, extra_damping=None):
    rad = radiation or RadiationModel(
        A=np.zeros((0, 0)), B=np.zeros((0, 1)), C=np.zeros((1, 0)), D=np.zeros((1, 1)),
        dofs=("Heave",), state_dof=np.zeros(0, int),
    )
    return cummins_model(
        rad, mass=[[m]], added_mass_inf=[[0.0]], stiffness=[[k]], extra_damping=extra_damping
    )


@pytest.fixture(scope="module")
def cylinder(data_dir):
    h = read(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    fit = cummins.fit_radiation(h)  # the package's identification, defaults (order 5 here)
    return h, fit, cummins_model(fit, h)


# ----------------------------------------------------------------------------- model assembly


def test_cummins_model_errors_name_the_argument():
    w = np.linspace(0.1, 2, 10)
    h = cummins.build_hydro(w, np.ones((10, 1, 1)), np.zeros((10, 1, 1)), ["Heave"])
    part = coupling("Heave", "Heave", [1.0, 0.0], [1, 1, 1])
    fit = RadiationFit(
        couplings={("Heave", "Heave"): part}, dofs=("Heave",), added_mass_inf=[[1.0]]
    )
    with pytest.raises(ModelError, match=r"mass="):
        cummins_model(fit, h)
    with pytest.raises(ModelError, match=r"stiffness="):
        cummins_model(fit, h, mass=[[1.0]])
    with pytest.raises(ModelError, match=r"added_mass_inf="):
        cummins_model(radiation_model(fit), h, mass=[[1.0]], stiffness=[[1.0]])
    with pytest.raises(ModelError, match=r"mass: expected shape \(1, 1\)"):
        cummins_model(fit, mass=np.eye(2), stiffness=[[1.0]])
    m = cummins_model(fit, h, mass=[[2.0]], stiffness=[[3.0]], extra_damping=[[0.5]])
    assert m.added_mass_inf[0, 0] == 1.0 and m.extra_damping[0, 0] == 0.5


def test_state_space_transfer_is_the_laplace_transform_of_eq_4():
    # H(s) = [s²(M + A∞) + s(K̂(s) + B_e) + G]⁻¹ against the assembled state space
    fits = {("Heave", "Heave"): coupling("Heave", "Heave", [2.0, 0.0], [1.0, 1.2, 0.8]),
            ("Heave", "Pitch"): coupling("Heave", "Pitch", [0.3, 0.0], [1.0, 0.5, 2.0]),
            ("Pitch", "Pitch"): coupling("Pitch", "Pitch", [1.0, 1.0, 0.0], [1.0, 2.0, 3.0, 1.0])}
    ainf = [[1.0, 0.2], [0.2, 3.0]]
    fit = RadiationFit(couplings=fits, dofs=("Heave", "Pitch"), added_mass_inf=ainf)
    M, G, Be = np.diag([4.0, 9.0]), np.array([[5.0, 0.5], [0.5, 7.0]]), np.diag([0.1, 0.0])
    model = cummins_model(fit, mass=M, stiffness=G, extra_damping=Be)
    A, B, C, D = cummins_state_space(model)
    w = np.linspace(0.05, 5, 50)
    Kh = model.radiation.frequency_response(w)
    from cummins.models import ss_frequency_response

    H = ss_frequency_response(A, B, C, D, w)
    for k, wk in enumerate(w):
        s = 1j * wk
        ref = np.linalg.inv(s * s * (M + fit.added_mass_inf) + s * (Kh[k] + Be) + G)
        np.testing.assert_allclose(H[k, :2], ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
        atol = 1e-12 * np.abs(s * ref).max()
        np.testing.assert_allclose(H[k, 2:], s * ref, rtol=1e-10, atol=atol)


# ----------------------------------------------------------------------------- exact discretisation


def test_free_decay_of_mass_spring_is_exact():
    model = sdof_model()
    t = np.arange(0, 20, 0.1)
    ds = free_decay(model, t, x0=[0.3])
    wn = 2.0
    np.testing.assert_allclose(ds.displacement.values[:, 0], 0.3 * np.cos(wn * t), atol=1e-12)
    np.testing.assert_allclose(ds.velocity.values[:, 0], -0.3 * wn * np.sin(wn * t), atol=1e-12)


def test_zoh_exact_for_steps_and_foh_exact_for_ramps():
    model = sdof_model()
    t = np.arange(0, 10, 0.25)
    wn, k = 2.0, 8.0
    step = simulate(model, t, force=np.full((t.size, 1), 4.0), hold="zoh")
    x_step = 4.0 / k * (1 - np.cos(wn * t))
    np.testing.assert_allclose(step.displacement.values[:, 0], x_step, atol=1e-12)
    ramp = simulate(model, t, force=(3.0 * t)[:, None], hold="foh")
    x_ramp = 3.0 / k * (t - np.sin(wn * t) / wn)
    np.testing.assert_allclose(ramp.displacement.values[:, 0], x_ramp, atol=1e-12)
    # ZOH on a ramp is a half-step late: first-order error, visible
    late = simulate(model, t, force=(3.0 * t)[:, None], hold="zoh")
    assert np.abs(late.displacement.values[:, 0] - ramp.displacement.values[:, 0]).max() > 1e-3


def test_batched_propagation_equals_step_by_step():
    fits = {("Heave", "Heave"): coupling("Heave", "Heave", [2.0, 1.0, 0.0], [1.0, 1.2, 0.8, 0.3])}
    model = cummins_model(RadiationFit(couplings=fits, dofs=("Heave",), added_mass_inf=[[1.0]]),
                          mass=[[3.0]], stiffness=[[5.0]])
    t = np.arange(0, 50, 0.1)
    F = np.sin(0.7 * t)[:, None] + 0.3 * np.cos(2.1 * t)[:, None]
    A, B, _, _ = cummins_state_space(model)
    Phi, G0, G1 = discretize(A, B, 0.1, hold="foh")
    z = np.zeros(A.shape[0])
    z[0] = 0.2
    ref = [z[0]]
    for k in range(t.size - 1):
        z = Phi @ z + G0 @ F[k] + G1 @ F[k + 1]
        ref.append(z[0])
    for block in (1, 7, 32, 10_000):
        ds = simulate(model, t, force=F, x0=[0.2], hold="foh", block=block)
        np.testing.assert_allclose(ds.displacement.values[:, 0], ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    ("t", "match"),
    [
        (np.array([0.0, 0.1, 0.3]), "uniformly spaced"),
        (np.array([0.0, 0.2, 0.1]), "strictly increasing"),
        (np.array([0.0]), "at least 2"),
        (np.array([0.0, np.nan]), "NaN"),
        (np.zeros((2, 2)), "1-D"),
    ],
)
def test_time_grid_errors(t, match):
    with pytest.raises(ModelError, match=match):
        simulate(sdof_model(), t)


def test_input_errors():
    model = sdof_model()
    t = np.arange(5) * 0.1
    with pytest.raises(ModelError, match=r"force: expected shape \(len\(t\), n_dof\) = \(5, 1\)"):
        simulate(model, t, force=np.zeros((4, 1)))
    with pytest.raises(ModelError, match="hold must be"):
        simulate(model, t, hold="cubic")
    with pytest.raises(ModelError, match="x0: expected 1 values"):
        simulate(model, t, x0=[1.0, 2.0])
    with pytest.raises(ModelError, match="CumminsModel"):
        simulate("model", t)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- against the data


def test_cylinder_irregular_state_space_agrees_with_direct_convolution(cylinder):
    h, fit, model = cylinder
    # dt = 0.025 s so that the reference's own O(dt²) error (0.85 % at dt = 0.05 s, 2.7 % at
    # 0.1 s against a converged run) stays well inside the 1 % being tested
    dt = 0.025
    t = np.arange(0, 600 + dt / 2, dt)
    F = wave_excitation(h, t, hs=3.0, tp=9.0, seed=1)
    ss = simulate(model, t, force=F, hold="foh")  # FOH: the force is smooth, like the reference's
    cv = simulate_convolution(h, t, model=model, force=F)
    x_ss, x_cv = ss.displacement.values[:, 0], cv.displacement.values[:, 0]
    err = rms(x_ss - x_cv) / rms(x_cv)
    # issue 5: within 1 % RMS of the response. What remains is K̂ against K (the fit) and the
    # reference's Newmark/trapezoid error.
    assert err < 0.01  # measured 0.17 % (seed 1; 0.18 % seed 2)
    v_ss, v_cv = ss.velocity.values[:, 0], cv.velocity.values[:, 0]
    assert rms(v_ss - v_cv) / rms(v_cv) < 0.01
    assert rms(x_cv) > 0.5  # a real response (Hs = 3 m near the heave resonance), not ~0


def test_convolution_with_the_model_kernel_converges_to_the_exact_solution(cylinder):
    # same kernel on both sides (K̂(t) from the fit): only the reference's time stepping differs,
    # and that error must fall like dt² (a first-order slip in the history would show here)
    h, fit, model = cylinder
    errs = []
    for dt in (0.1, 0.05):
        t = np.arange(0, 200 + dt / 2, dt)
        F = np.c_[1e5 * np.sin(0.8 * t) * (1 - np.exp(-t / 10))]
        ss = simulate(model, t, force=F, hold="foh")
        Kh = impulse_response(model.radiation, np.arange(0, 60, dt))
        cv = simulate_convolution(Kh, t, model=model, force=F, kernel_tolerance=1e-8)
        x_ss, x_cv = ss.displacement.values[:, 0], cv.displacement.values[:, 0]
        errs.append(rms(x_ss - x_cv) / rms(x_ss))
    assert errs[1] < errs[0] / 3.0  # second order: ratio 4 expected


@pytest.mark.parametrize("omega", [0.5, 0.85, 1.5])
def test_regular_wave_amplitude_matches_the_rao_of_the_data(cylinder, omega):
    h, fit, model = cylinder
    dt = 0.05
    t = np.arange(0, 1200 + dt / 2, dt)
    F = wave_excitation(h, t, regular=(1.0, omega))
    x = simulate(model, t, force=F, hold="foh").displacement.values[:, 0]
    # transients of the heave resonance have died out (checked: from 900 s or 1200 s, the
    # amplitudes agree to 1e-6)
    late = t >= 900.0
    G = np.c_[np.cos(omega * t[late]), np.sin(omega * t[late])]
    amp = np.hypot(*np.linalg.lstsq(G, x[late], rcond=None)[0])
    H = force_to_motion_data(h, [omega]).values[0, 0, 0]
    X = h.excitation_force.sel(omega=omega).values[0, 0]
    rao = abs(H * X)
    assert amp == pytest.approx(rao, rel=0.01)  # issue 5: within 1 % (measured ≤ 0.063 %)


# ----------------------------------------------------------------------------- energy (passivity)


def test_free_decay_energy_never_exceeds_its_start_passive_model():
    # known passive K̂: sum of a_k s/(s² + 2ζ_k w_k s + w_k²), a_k > 0, Re K̂(jω) ≥ 0 for all ω
    parts = [(3.0, 0.2, 0.7), (1.0, 0.05, 1.9)]
    from numpy.polynomial import polynomial as P

    num, den = np.zeros(1), np.ones(1)
    for a, z, w in parts:
        d = np.array([1.0, 2 * z * w, w * w])
        num = np.polyadd(np.polymul(num, d), np.polymul([a, 0.0], den))
        den = np.polymul(den, d)
    del P
    part = coupling("Heave", "Heave", np.trim_zeros(num, "f"), den, True)
    fit = RadiationFit(
        couplings={("Heave", "Heave"): part}, dofs=("Heave",), added_mass_inf=[[1.0]]
    )
    assert np.all(fit["Heave", "Heave"].damping(np.logspace(-3, 3, 2000)) >= 0)
    model = cummins_model(fit, mass=[[2.0]], stiffness=[[4.0]])
    t = np.arange(0, 200, 0.05)
    E = mechanical_energy(model, free_decay(model, t, x0=[1.0])).values
    assert np.all(E <= E[0] * (1 + 1e-12))
    assert E[-1] < 1e-3 * E[0]  # and it does go away
    # boundary: a non-passive K̂ (negative damping) feeds energy in, and the check catches it
    neg = coupling("Heave", "Heave", [-0.3, 0.0], [1.0, 0.4, 1.44])
    bad = RadiationFit(
        couplings={("Heave", "Heave"): neg}, dofs=("Heave",), added_mass_inf=[[1.0]]
    )
    bad_model = cummins_model(bad, mass=[[2.0]], stiffness=[[4.0]])
    with pytest.warns(PassivityWarning, match="unstable: pole at"):
        decay = free_decay(bad_model, t, x0=[1.0])
    Eb = mechanical_energy(bad_model, decay).values
    assert Eb.max() > 1.5 * Eb[0]


def test_energy_with_storage_never_increases():
    # Known truth with a known storage function: K̂ = Σ a_k s/(s² + 2ζ_k w_k s + w_k²) realised
    # as ẋ1 = x2, ẋ2 = −w² x1 − 2ζw x2 + ξ̇, μ = a x2. With V = Σ (a/2)(x2² + w² x1²),
    # d(E + V)/dt = −Σ 2 a ζ w x2² ≤ 0 at every instant (KYP storage of a passive system).
    parts = [(3.0, 0.2, 0.7), (1.0, 0.05, 1.9)]
    A = np.zeros((4, 4))
    B = np.zeros((4, 1))
    C = np.zeros((1, 4))
    for k, (a, z, w) in enumerate(parts):
        A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = [[0.0, 1.0], [-w * w, -2 * z * w]]
        B[2 * k + 1, 0] = 1.0
        C[0, 2 * k + 1] = a
    rad = RadiationModel(A=A, B=B, C=C, D=np.zeros((1, 1)), dofs=("Heave",),
                         state_dof=np.zeros(4, int))
    model = cummins_model(rad, mass=[[2.0]], added_mass_inf=[[1.0]], stiffness=[[4.0]])
    t = np.arange(0, 100, 0.02)
    ds = simulate(model, t, x0=[1.0], v0=[0.5], radiation_states=True)
    x = ds.radiation_state.values
    V = sum(0.5 * a * (x[:, 2 * k + 1] ** 2 + w * w * x[:, 2 * k] ** 2)
            for k, (a, z, w) in enumerate(parts))
    total = mechanical_energy(model, ds).values + V
    assert np.all(np.diff(total) <= 1e-12 * total[0])
    assert total[-1] < 1e-3 * total[0]
    # ... while the mechanical energy alone does rise at times (energy given back by the memory)
    assert np.any(np.diff(mechanical_energy(model, ds).values) > 0)


def test_free_decay_energy_cylinder_fit(cylinder):
    h, fit, model = cylinder
    assert fit["Heave", "Heave"].passive  # the fit is passive (decided exactly by the fitting code)
    t = np.arange(0, 300, 0.05)
    ds = free_decay(model, t, x0=[1.0])
    E = mechanical_energy(model, ds).values
    # Passivity bounds the work the fluid memory can return: ∫_0^t ξ̇ μ ≥ 0, so E(t) ≤ E(0).
    # It does not make E monotone: the memory states hold energy and give some back (here E
    # rises in 850 of 6000 steps, by up to 1e-4 E(0)), so the bound, not monotonicity, is tested.
    assert np.all(E <= E[0] * (1 + 1e-9))
    assert E[-1] < 0.05 * E[0]


def test_cylinder_decay_test_agrees_with_convolution(cylinder):
    h, fit, model = cylinder
    dt = 0.025
    t = np.arange(0, 120, dt)
    x_ss = free_decay(model, t, x0=[1.0]).displacement.values[:, 0]
    x_cv = simulate_convolution(h, t, model=model, x0=[1.0]).displacement.values[:, 0]
    # measured 0.15 % RMS at dt = 0.025 s (0.6 % at 0.05 s: the reference's O(dt²) error)
    assert rms(x_ss - x_cv) / rms(x_cv) < 0.01


# ----------------------------------------------------------------------------- waves


def test_spectrum_variance_and_peak():
    w = np.linspace(0.01, 10, 200_001)
    for spec in ("jonswap", "pm"):
        S = wave_spectrum(w, hs=3.0, tp=9.0, spectrum=spec)
        assert np.trapezoid(S, w) == pytest.approx(3.0**2 / 16, rel=1e-3)
        assert w[np.argmax(S)] == pytest.approx(2 * np.pi / 9.0, rel=1e-3)
    with pytest.raises(ModelError, match="jonswap"):
        wave_spectrum(w, hs=1, tp=5, spectrum="bretschneider")


def test_wave_excitation_regular_and_irregular(cylinder):
    h = cylinder[0]
    t = np.arange(0, 600, 0.1)
    X = h.excitation_force.sel(omega=0.8).values[0, 0]
    reg = wave_excitation(h, t, regular=(2.0, 0.8))
    # e^{-iωt} convention: F(t) = Re(X a e^{-iωt}) for η(t) = a cos(ωt)
    F_ref = np.real(X * 2.0 * np.exp(-0.8j * t))
    np.testing.assert_allclose(reg.values[:, 0], F_ref, rtol=1e-12, atol=1e-6 * abs(X))
    np.testing.assert_allclose(reg.wave_elevation.values, 2.0 * np.cos(0.8 * t), atol=1e-12)
    a = wave_excitation(h, t, hs=3.0, tp=9.0, seed=7)
    b = wave_excitation(h, t, hs=3.0, tp=9.0, seed=7)
    c = wave_excitation(h, t, hs=3.0, tp=9.0, seed=8)
    np.testing.assert_array_equal(a.values, b.values)
    assert not np.allclose(a.values, c.values)
    # the record is one period of the sea (N = len(t) = 6000 is a fast FFT size), so with
    # deterministic amplitudes its variance is exactly the in-band part of Hs²/16
    assert a.attrs["variance_fraction_in_band"] > 0.99
    var = 3.0**2 / 16 * a.attrs["variance_fraction_in_band"]
    assert np.var(a.wave_elevation.values) == pytest.approx(var, rel=1e-9)
    with pytest.raises(HydroDataError, match="heading"):
        wave_excitation(h, t, hs=3.0, tp=9.0, heading=1.0)
    with pytest.raises(HydroDataError, match="outside the data band"):
        wave_excitation(h, t, regular=(1.0, 9.0))
    with pytest.raises(ModelError, match="hs= and tp="):
        wave_excitation(h, t)
    with pytest.warns(HydroDataWarning, match="of the wave variance"):
        wave_excitation(h, t, hs=1.0, tp=1.0)  # ω_p = 6.3 rad/s, above the 4 rad/s data band


def test_write_motions_nc_and_csv(tmp_path):
    model = sdof_model()
    ds = free_decay(model, np.arange(0, 1, 0.1), x0=[0.1])
    p = write_motions(ds, tmp_path / "m.nc")
    back = xr.open_dataset(p)
    np.testing.assert_array_equal(back.displacement.values, ds.displacement.values)
    back.close()
    q = write_motions(ds, tmp_path / "m.csv")
    head = q.read_text().splitlines()[0]
    assert head == "time [s],Heave displacement [m],Heave velocity [m/s],Heave force [N]"
    arr = np.loadtxt(q, delimiter=",", skiprows=1)
    np.testing.assert_allclose(arr[:, 1], ds.displacement.values[:, 0], rtol=1e-9)
    with pytest.raises(FileExistsError):
        write_motions(ds, q)
    with pytest.raises(ModelError, match=".nc or .csv"):
        write_motions(ds, tmp_path / "m.txt")


def test_model_state_space_method_and_state_count():
    model = sdof_model()
    A, B, C, D = model.state_space()
    assert model.n_states == A.shape[0] == 2
    np.testing.assert_array_equal(A, cummins_state_space(model)[0])


def test_convolution_input_errors(cylinder):
    h, _, model = cylinder
    t = np.arange(0, 10, 0.1)
    with pytest.raises(ModelError, match="Dataset"):
        simulate_convolution(np.zeros(3), t, model=model)  # type: ignore[arg-type]
    Kh = impulse_response(model.radiation, np.arange(0, 5, 0.2))
    with pytest.raises(ModelError, match="simulation step"):
        simulate_convolution(Kh, t, model=model)
    bare = h.drop_vars("inertia_matrix")
    with pytest.raises(ModelError, match="mass="):
        simulate_convolution(bare, t)


def test_barge_six_dof_state_space_agrees_with_convolution(data_dir):
    # the MIMO path in time: 8 fitted couplings (with Surge-Pitch, Sway-Roll), coupled M and G
    h = read(data_dir / "capytaine" / "barge_6dof_deep.nc")
    model = cummins_model(cummins.fit_radiation(h), h)
    dt = 0.05
    t = np.arange(0, 400 + dt / 2, dt)
    F = wave_excitation(h, t, hs=3.0, tp=9.0, heading=0.0, seed=3)
    # the wave starts at full strength and surge has no restoring: it drifts, and says so
    with pytest.warns(DriftWarning, match="Surge"):
        ss = simulate(model, t, force=F, hold="foh")
    cv = simulate_convolution(h, t, model=model, force=F)
    for dof in ("Heave", "Pitch"):
        a = ss.displacement.sel(dof=dof).values
        b = cv.displacement.sel(dof=dof).values
        # measured 0.60 % (heave) and 0.40 % (pitch); 1 % as for the cylinder
        assert rms(a - b) / rms(b) < 0.01, dof
    # Surge is free (no stiffness): its slow drift depends on B̂11 below the first data
    # frequency, where the fit and the linear interpolation of (9) differ by design, so it is
    # not compared. Sway, roll, yaw are not excited in head seas (symmetric hull):
    assert np.abs(ss.displacement.sel(dof="Roll").values).max() < 1e-9


# ----------------------------------------------------------------------------- ramp and drift


def two_dof_model(k_surge=0.0, extra_stiffness=None, extra_damping=None):
    """Surge (free unless k_surge) and heave (k = 8 N/m) of a 2 kg body, no fluid memory."""
    rad = RadiationModel(
        A=np.zeros((0, 0)), B=np.zeros((0, 2)), C=np.zeros((2, 0)), D=np.zeros((2, 2)),
        dofs=("Surge", "Heave"), state_dof=np.zeros(0, int),
    )
    return cummins_model(
        rad, mass=np.diag([2.0, 2.0]), added_mass_inf=np.zeros((2, 2)),
        stiffness=np.diag([k_surge, 8.0]), extra_stiffness=extra_stiffness,
        extra_damping=extra_damping,
    )


def test_a_free_dof_pushed_by_a_sudden_sine_drifts_and_is_told_so():
    # F = F0 sin(ωt) from t = 0 on a free mass m: v = F0/(m ω) (1 − cos ωt), a mean velocity
    # F0/(m ω) = 0.5 m/s that never goes: x grows by 0.5 m/s × 100 s = 50 m, against an
    # oscillation of amplitude F0/(m ω²) = 0.5 m (standard deviation 0.5/√2 m) about the trend
    model = two_dof_model()
    t = np.arange(0, 100 + 0.005, 0.01)
    F = np.c_[np.sin(t), np.sin(t)]
    with pytest.warns(DriftWarning, match=r"Surge .*Add mooring stiffness or damping"):
        res = simulate(model, t, force=F)
    d = drift(model, res)
    assert list(d) == ["Surge"]  # heave has its spring: not a free DOF
    assert d["Surge"]["drifts"]
    assert d["Surge"]["trend"] == pytest.approx(50.0, rel=0.01)  # closed form above
    assert d["Surge"]["std_about_trend"] == pytest.approx(0.5 / np.sqrt(2), rel=0.02)
    # a mooring spring makes surge a restored DOF: no warning, nothing reported
    moored = two_dof_model(extra_stiffness=np.diag([8.0, 0.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate(moored, t, force=F)
    assert drift(moored, res) == {}


def test_a_free_dof_pushed_by_a_sudden_cosine_does_not_drift():
    # F = F0 cos(ωt): v = F0/(m ω) sin ωt has zero mean, x = F0/(m ω²)(1 − cos ωt) oscillates
    # about its mean 0.5 m with standard deviation 0.5/√2 m: |mean| = √2 σ, inside the 3 σ bound
    model = two_dof_model()
    t = np.arange(0, 100 * np.pi + 0.005, 0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate(model, t, force=np.c_[np.cos(t), np.zeros_like(t)])
    d = drift(model, res)["Surge"]
    assert d["mean"] == pytest.approx(0.5, rel=0.01)
    assert not d["drifts"] and abs(d["mean"]) < DRIFT_BOUND * d["std_about_trend"]


def test_the_wave_ramp_fades_force_and_elevation_in_and_is_recorded(cylinder):
    h, _, model = cylinder
    t = np.arange(0, 600, 0.1)
    full = wave_excitation(h, t, hs=3.0, tp=9.0, seed=7)
    ramped = wave_excitation(h, t, hs=3.0, tp=9.0, seed=7, ramp=27.0)
    assert full.attrs["ramp_s"] == 0.0 and ramped.attrs["ramp_s"] == 27.0
    fade = 0.5 * (1 - np.cos(np.pi * np.clip(t / 27.0, 0, 1)))
    np.testing.assert_allclose(ramped.values, full.values * fade[:, None], rtol=1e-13, atol=0)
    np.testing.assert_allclose(ramped.wave_elevation.values, full.wave_elevation.values * fade,
                               rtol=1e-13, atol=0)
    assert ramped.values[0, 0] == 0.0
    np.testing.assert_array_equal(ramped.values[t >= 27.0], full.values[t >= 27.0])
    res = simulate(model, t, force=ramped)
    assert res.attrs["ramp_s"] == 27.0
    for bad in (-1.0, float("nan"), "long"):
        with pytest.raises(ModelError, match="ramp"):
            wave_excitation(h, t, hs=3.0, tp=9.0, ramp=bad)


def test_a_ramp_removes_most_of_the_drift_of_a_free_dof():
    # the free mass of above under F0 sin(ωt) faded in over T: the lasting velocity falls from
    # F0/(m ω) to a small fraction of it (the half-cosine's spectrum at ω, ∝ 1/(ωT)² once
    # ωT ≫ π); T = 20 periods gives a factor well beyond 100
    model = two_dof_model()
    t = np.arange(0, 400 + 0.005, 0.01)
    F = np.sin(t)
    fade = 0.5 * (1 - np.cos(np.pi * np.clip(t / (40 * np.pi), 0, 1)))
    with pytest.warns(DriftWarning):
        sudden = drift(model, simulate(model, t, force=np.c_[F, F]))["Surge"]
    gentle = drift(model, simulate(model, t, force=np.c_[F * fade, F * fade],
                                   check_drift=False))["Surge"]
    assert abs(gentle["trend"]) < abs(sudden["trend"]) / 100
