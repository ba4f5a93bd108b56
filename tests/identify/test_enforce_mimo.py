"""MIMO passivity enforcement on the residues (issue 8, appendix A.5).

Known truth first (the 2-DOF constructions of ``passivity_cases``, whose violation band is
known from polynomial roots), then the shared vessels through the thorough ``"mimo"`` step;
every result is certified by the exact test (tests/validate/test_mimo_passivity.py tests it).
"""

from __future__ import annotations

import numpy as np
import pytest
from passivity_cases import (
    DOFS,
    P1,
    POLES,
    Q,
    dense_min_eig,
    two_dof_fit,
)

from cummins.errors import PassivityWarning
from cummins.identify.enforce_mimo import enforce_passivity
from cummins.models import RadiationFit
from cummins.realize import radiation_model
from cummins.validate.passivity import (
    check_passivity,
)


def test_enforcement_makes_it_passive_and_keeps_the_constraints():
    fit = two_dof_fit(P1, P1, Q)
    res = enforce_passivity(fit)
    assert res.changed and res.passive
    assert check_passivity(res.model).passive
    assert check_passivity(res.fit).passive
    model = res.model
    # symmetric: one set of residues realises K̂_12 and K̂_21
    w = np.geomspace(1e-3, 1e2, 4001)
    H = model.frequency_response(w)
    np.testing.assert_allclose(H[:, 0, 1], H[:, 1, 0], rtol=1e-12, atol=0)
    assert dense_min_eig(model, w).min() > -1e-12 * np.abs(H).max()
    for cf in res.fit.couplings.values():
        assert cf.num[-1] == 0.0  # zero at s = 0
        np.testing.assert_array_equal(cf.den, fit[cf.key].den)  # poles kept
        assert abs((cf.C @ np.linalg.solve(cf.A, cf.B))[0, 0]) < 1e-12 * np.abs(cf.C).sum()
        if cf.is_diagonal:
            assert (cf.C @ cf.B)[0, 0] > 0 and cf.passive
    # without data the change of each coupling's own response is reported; the cross term
    # has to shrink by the order of the violation depth (10 % of the scaled peak)
    assert 0 < res.cost["Surge,Pitch"]["relative_change"] < 0.5
    assert res.cost["Surge,Surge"]["relative_change"] < 0.5
    assert all(cf.info["mimo_passivity"]["metrics_not_remeasured"]
               for cf in res.fit.couplings.values())


def test_enforcement_against_data_with_hydro():
    """Data from a passive truth (q = 0.95 p), model non-passive: the enforced model is
    certified and closer to the data than the non-passive input on the cross-coupling."""
    from cummins.hydro import build_hydro

    # the truth has other poles than the model: the data are not in the model class
    truth = radiation_model(two_dof_fit(P1, P1, 0.95 * P1, den=np.real(np.poly(POLES * 1.03))))
    w = np.geomspace(0.05, 5.0, 60)
    K = truth.frequency_response(w)
    ainf = np.diag([2e5, 3e9])
    A = np.imag(K / w[:, None, None]) + ainf[None]
    B = np.real(K)
    hydro = build_hydro(w, A, B, DOFS, added_mass_inf=ainf)
    bad = two_dof_fit(P1, P1, Q)
    bad = RadiationFit(couplings=bad.couplings, dofs=DOFS, added_mass_inf=ainf, symmetric=True)
    res = enforce_passivity(bad, hydro)
    assert res.passive and res.data_passive
    for key, c in res.cost.items():
        assert c["relerrK_after"] <= c["relerrK_before"] + 1e-12, key
    # the re-measured metrics of the rebuilt CouplingFit agree with the reported cost
    for key, cf in res.fit.couplings.items():
        assert cf.metrics["relerrK"] == pytest.approx(
            res.cost[f"{key[0]},{key[1]}"]["relerrK_after"], rel=1e-6
        )


# --------------------------------------------------------------------------------------------
# real data: the default pipeline + MIMO enforcement (issue 8)
# --------------------------------------------------------------------------------------------


def _pipeline(hydro, caught=None):
    import warnings

    from cummins.identify import fit_radiation
    from cummins.identify.enforce_mimo import enforce_radiation_passivity

    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")  # the readers' data-quality warnings are not the point
        fit = fit_radiation(hydro, passivity="diagonal")  # the per-coupling fit, then MIMO
        new = enforce_radiation_passivity(fit, hydro)
    if caught is not None:
        caught.extend(str(w.message) for w in got if issubclass(w.category, PassivityWarning))
    return fit, new


def _within_ten_percent(ratios):
    """Issue 8: each coupling's relerrK worsened by at most 10 % of its value."""
    over = {f"{k[0]},{k[1]}": round(r, 4) for k, r in ratios.items() if r > 1.10}
    assert not over, over


def _table(name, fit, new):
    before, after = check_passivity(fit), check_passivity(new)
    print(f"\n{name}: per-coupling model passive={before.passive} (bands {len(before.bands)}, "
          f"worst {before.margin:.2e} of the DOF-scaled peak); "
          f"MIMO-enforced passive={after.passive}; "
          f"states {radiation_model(fit).n_states} -> {radiation_model(new).n_states}")
    ratios = {}
    for k, cf in new.couplings.items():
        r0, r1 = fit[k].metrics["relerrK"], cf.metrics["relerrK"]
        ratios[k] = r1 / r0
        tag = " (common poles)" if "compact" in cf.info else ""
        print(f"  {k[0] + ',' + k[1]:>16s} relerrK {r0:.3%} -> {r1:.3%}  x{r1 / r0:.3f}{tag}")
    return after, ratios


@pytest.fixture(scope="module")
def semisub_mimo(data_dir):
    from cummins import read_hydro

    hydro = read_hydro(data_dir / "mss" / "semisub" / "semisub.1")
    fit, new = _pipeline(hydro)
    return hydro, fit, new


@pytest.mark.slow
def test_semisub_mimo_passive_within_ten_percent(semisub_mimo):
    hydro, fit, new = semisub_mimo
    after, ratios = _table("semisub", fit, new)
    assert after.passive
    # issue 8: each coupling's relerrK worsened by at most 10 % of its value
    for k, r in ratios.items():
        assert r <= 1.10, k
    for cf in new.couplings.values():
        assert cf.stable and np.all(cf.poles.real < 0)
        assert abs((cf.C @ np.linalg.solve(cf.A, cf.B))[0, 0]) < (
            1e-9 * np.abs(cf.C).sum() * np.abs(cf.B).sum() / np.abs(cf.poles).min())
        if cf.is_diagonal:
            assert cf.passive and (cf.C @ cf.B)[0, 0] > 0


@pytest.mark.slow
def test_barge_mimo_passive(data_dir):
    import warnings

    from cummins import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = read_hydro(data_dir / "capytaine" / "barge_6dof_deep.nc")
    fit, new = _pipeline(hydro)
    after, ratios = _table("barge", fit, new)
    assert after.passive
    assert all(cf.stable for cf in new.couplings.values())
    # sway-roll needs pole pairs at its violation bands (0-0.13 and 0.38-0.43 rad/s, where
    # B(ω) is nearly singular) besides those above the band: measured worst x1.09 (roll,
    # whose data are not causal); x1.11 with the pairs above the band only, x1.58 with the
    # per-coupling poles
    _within_ten_percent(ratios)


def _read_quiet(path, **kw):
    import warnings

    from cummins import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # reciprocity / negative-damping warnings of the readers
        return read_hydro(path, **kw)


@pytest.mark.slow
def test_fpso_mimo_passive_and_data_not_passive_said(data_dir):
    # fpso.out carries no rho/g/ULEN (MSS README: 1025 kg/m^3, 9.81 m/s^2, ULEN = 1 m)
    hydro = _read_quiet(data_dir / "mss" / "fpso" / "fpso.1", rho=1025.0, g=9.81, ulen=1.0)
    said = []
    fit, new = _pipeline(hydro, said)
    after, ratios = _table("FPSO", fit, new)
    assert after.passive
    assert all(cf.stable for cf in new.couplings.values())
    for cf in new.couplings.values():
        if cf.is_diagonal:
            assert cf.passive
    # the FPSO's B(ω) is not positive semidefinite (irregular-frequency spikes, 6.8 %
    # reciprocity error): issue 8 wants that said, and the nearest passive data fitted
    assert any("data are not passive" in m for m in said), said
    dist = {k: cf.info["mimo_passivity"].get("data_distance_to_passive")
            for k, cf in new.couplings.items() if "mimo_passivity" in cf.info}
    print("FPSO data distance to the nearest passive data (relerrK units):",
          {f"{k[0]},{k[1]}": round(v, 4) for k, v in dist.items() if v is not None})
    assert any(v is not None and v > 0 for v in dist.values())
    # measured worst x1.06 (roll): sway-roll-yaw with pole pairs at its violation bands
    # (common poles x1.24); surge-heave-pitch with common poles weighed by the per-coupling
    # relerrK (x1.03), after the irregular frequency 1.27 rad/s is dropped (it was x1.83)
    _within_ten_percent(ratios)


@pytest.mark.slow
def test_two_cylinders_mimo_passive(data_dir):
    hydro = _read_quiet(data_dir / "capytaine" / "two_cylinders_deep.nc")
    fit, new = _pipeline(hydro)
    after, ratios = _table("two cylinders", fit, new)
    assert after.passive
    assert all(cf.stable for cf in new.couplings.values())
    # the 12-DOF body-body model decouples into the symmetric (surge, heave, pitch of both
    # bodies) and antisymmetric (sway, roll) groups; yaw is null (README)
    comps = sorted(len(c) for c in after.components)
    assert comps[-1] == 6
    # issue 8: each coupling's relerrK worsened by at most 10 % of its value. With common
    # poles for the 6-DOF group (compact_max_dofs=6) every coupling ends below its
    # per-coupling relerrK (measured worst 0.84x; residues only: up to 3.8x)
    for k, r in ratios.items():
        assert r <= 1.10, (k, r)


@pytest.mark.slow
# surge, sway and yaw have no restoring: a random initial velocity carries the body away, which
# the simulation rightly warns of; the energy bound is the point here
@pytest.mark.filterwarnings("ignore::cummins.errors.DriftWarning")
def test_free_decay_energy_never_exceeds_initial(semisub_mimo):
    """100 random initial states, radiation memory at rest: E(t) ≤ E(0) for a passive K̂.

    From rest, E(T) − E(0) = −∫ ξ̇ᵀ μ dt ≤ −V_rad(T) ≤ 0 (A.5); the simulation propagates the
    linear model exactly (matrix exponential), so the only slack is roundoff (1e-9 of E(0)).
    E(t) need not decrease monotonically (the memory gives energy back), only stay ≤ E(0).
    """
    import scipy.linalg

    from cummins.timedomain import cummins_model, cummins_state_space, free_decay, mechanical_energy

    hydro, _, new = semisub_mimo
    model = cummins_model(new, hydro)
    dt, nt = 0.5, 600
    t = np.arange(nt) * dt
    rng = np.random.default_rng(8)
    n = len(model.dofs)
    X0 = rng.normal(size=(n, 100)) * np.array([1.0, 1.0, 1.0, 0.05, 0.05, 0.05])[:, None]
    V0 = rng.normal(size=(n, 100)) * np.array([0.5, 0.5, 0.5, 0.02, 0.02, 0.02])[:, None]
    # all 100 seeds at once: z(t_k) = e^{A k dt} z0 exactly (the model is LTI and unforced)
    A, *_ = cummins_state_space(model)
    Phi = scipy.linalg.expm(A * dt)
    Z = np.zeros((A.shape[0], 100))
    Z[:n], Z[n : 2 * n] = X0, V0
    Mt = model.mass + model.added_mass_inf
    G = 0.5 * (model.stiffness + model.stiffness.T)
    E = np.empty((nt, 100))
    for k in range(nt):
        x, v = Z[:n], Z[n : 2 * n]
        E[k] = 0.5 * np.einsum("is,ij,js->s", v, Mt, v) + 0.5 * np.einsum("is,ij,js->s", x, G, x)
        Z = Phi @ Z
    rise = (E.max(axis=0) - E[0]) / E[0]
    print(f"\nsemisub free decay, 100 seeds, 300 s: max (E(t) − E(0))/E(0) = {rise.max():.2e}, "
          f"E(300 s)/E(0) in [{(E[-1] / E[0]).min():.3f}, {(E[-1] / E[0]).max():.3f}]")
    assert np.all(rise <= 1e-9)
    # the package's own simulation agrees for one seed
    Es = mechanical_energy(model, free_decay(model, t, x0=X0[:, 0], v0=V0[:, 0])).values
    np.testing.assert_allclose(Es, E[:, 0], rtol=1e-8)


def _energy_rise(fit, mass, stiffness, *, seeds=100, dt=0.25, nt=1200):
    """max_t (E(t) − E(0))/E(0) per seed of the free Cummins model from random (x0, v0), memory
    at rest; propagated exactly (matrix exponential), and the largest real part of its poles."""
    import scipy.linalg

    from cummins.timedomain import cummins_model, cummins_state_space

    model = cummins_model(fit, mass=mass, stiffness=stiffness)
    A, *_ = cummins_state_space(model)
    Phi = scipy.linalg.expm(A * dt)
    n = mass.shape[0]
    rng = np.random.default_rng(8)
    sc = 1.0 / np.sqrt(np.diag(mass))[:, None]
    Z = np.zeros((A.shape[0], seeds))
    Z[:n], Z[n : 2 * n] = rng.normal(size=(n, seeds)) * sc, rng.normal(size=(n, seeds)) * sc
    E = np.empty((nt, seeds))
    for k in range(nt):
        x, v = Z[:n], Z[n : 2 * n]
        E[k] = (0.5 * np.einsum("is,ij,js->s", v, mass, v)
                + 0.5 * np.einsum("is,ij,js->s", x, stiffness, x))
        Z = Phi @ Z
    return (E.max(axis=0) - E[0]) / E[0], float(np.linalg.eigvals(A).real.max())


def test_free_decay_tells_the_non_passive_model_from_the_enforced_one():
    """The energy test has teeth: the known non-passive 2-DOF model (diagonals passive, the
    cross term too strong on 0.3 < ω < 0.9 rad/s), put in a Cummins model whose natural
    frequencies (0.6 rad/s) lie in that band, creates energy from every one of 100 random
    initial states (the coupled system is unstable), while its enforced version never exceeds
    E(0) (A.5: from rest, E(T) − E(0) = −∫ ξ̇ᵀμ dt ≤ 0; slack 1e-9 for roundoff)."""
    fit = two_dof_fit(P1, P1, Q)
    mass = np.diag([1e7, 1e11])
    stiffness = mass * 0.6**2
    rise, growth = _energy_rise(fit, mass, stiffness)
    assert growth > 0 and np.all(rise > 1.0), (growth, rise.min())
    fixed = enforce_passivity(fit).fit
    rise_p, growth_p = _energy_rise(fixed, mass, stiffness)
    assert growth_p < 0
    assert np.all(rise_p <= 1e-9), rise_p.max()


@pytest.mark.slow
def test_symmetric_fit_is_enforced_against_the_data_it_was_fitted_on(data_dir):
    """A reciprocal fit was made on (X + Xᵀ)/2 (barge B24 and B42 differ by 2 %, README):
    enforcing it against the raw data must give what enforcing against the symmetric part
    gives, not charge the enforcement for an asymmetry no symmetric model can have."""
    from cummins.hydro import symmetrised
    from cummins.identify import fit_radiation

    hydro = _read_quiet(data_dir / "capytaine" / "barge_6dof_deep.nc")
    fit = fit_radiation(hydro, passivity="diagonal")
    assert fit.symmetric
    raw = enforce_passivity(fit, hydro)
    sym = enforce_passivity(fit, symmetrised(hydro))
    assert raw.passive and sym.passive
    for key, c in sym.cost.items():
        assert raw.cost[key]["relerrK_after"] == pytest.approx(c["relerrK_after"], rel=1e-9), key
        # and "before" is the fit's own relerrK: the cost starts where fit_radiation left off
        i, j = key.split(",")
        assert c["relerrK_before"] == pytest.approx(fit[(i, j)].metrics["relerrK"], rel=1e-6), key


def test_out_of_band_states_leave_the_model_unchanged():
    """The states added for the out-of-band variant carry zero residues: same K̂(jω) to
    roundoff, zero at s = 0 and relative degree one kept, 2 states per pair, all stable."""
    from cummins.identify.enforce_mimo import OUT_OF_BAND_PAIRS, _with_out_of_band_states

    fit = two_dof_fit(P1, P1, Q)
    w = np.geomspace(1e-3, 1e2, 400)
    for cf in fit.couplings.values():
        aug = _with_out_of_band_states(cf)
        assert aug.order == cf.order + 2 * len(OUT_OF_BAND_PAIRS)
        np.testing.assert_allclose(aug.frequency_response(w), cf.frequency_response(w),
                                   rtol=1e-9, atol=1e-12 * np.abs(cf.frequency_response(w)).max())
        assert aug.num[-1] == 0.0 and aug.num.size == aug.order  # zero at 0, rel. degree 1
        assert np.all(aug.poles.real < 0)
        top = cf.omega.max()
        assert sorted(np.round(aug.poles[aug.poles.imag > 0].__abs__() / top, 6))[-4:] == \
            sorted(round(f, 6) for f, _ in OUT_OF_BAND_PAIRS)
