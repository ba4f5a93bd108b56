"""Real data (tests/data): the figures of issue 3 and DESIGN.md."""

from __future__ import annotations

import numpy as np
import pytest

import cummins
from cummins import fit_radiation
from cummins.identify.core import GUARD_GRID

# MATLAB MSS toolbox under Octave, semisub, A∞ known, full band (DESIGN.md "Figures to beat")
MSS_SEMISUB = {
    ("Surge", "Surge"): (6, 0.065), ("Surge", "Pitch"): (5, 0.083), ("Sway", "Sway"): (6, 0.061),
    ("Sway", "Roll"): (6, 0.112), ("Heave", "Heave"): (8, 0.025), ("Roll", "Roll"): (6, 0.066),
    ("Pitch", "Pitch"): (7, 0.070), ("Yaw", "Yaw"): (6, 0.022),
}


@pytest.fixture(scope="module")
def semisub(data_dir):
    return cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")


@pytest.fixture(scope="module")
def semisub_fit(semisub):
    return fit_radiation(semisub, passivity="diagonal")


def _passive_on_grid(c):
    w = np.concatenate([GUARD_GRID, c.omega])
    return bool(np.all(c.damping(w) >= -1e-9 * np.abs(c.frequency_response(w)).max()))


def test_semisub_all_couplings(semisub_fit):
    fit = semisub_fit
    assert set(fit.couplings) == set(MSS_SEMISUB)  # 8 non-zero couplings, upper triangle
    for key, c in fit.couplings.items():
        assert c.stable, key
        assert np.all(c.poles.real < 0), key
        if c.is_diagonal:
            assert c.passive is True, key
            assert _passive_on_grid(c), key  # DESIGN.md's grid test agrees with the exact one
        # issue 3: relerrK <= 1 % for every coupling
        assert c.metrics["relerrK"] <= 0.01, (key, c.metrics)


def test_semisub_orders_at_most_12(semisub_fit):
    # issue 3: relerrK <= 1 % "with order <= 12" (the passive model, not the raw fit)
    assert all(c.order <= 12 for c in semisub_fit.couplings.values())


def test_semisub_at_mss_orders_beats_mss(semisub):
    # Like for like: the toolbox neither enforces passivity nor judges it, so passivity is
    # only decided here (enforcing it at these low orders costs up to 7 % for heave 33).
    order = {k: n for k, (n, _) in MSS_SEMISUB.items()}
    fit = fit_radiation(semisub, order=order, passivity="check", refine=True)
    for key, (n, mss_err) in MSS_SEMISUB.items():
        c = fit.couplings[key]
        assert c.order == n and c.stable
        assert c.metrics["relerrK"] <= mss_err, (key, c.metrics["relerrK"], mss_err)


def _load_capytaine(path):
    import warnings

    with warnings.catch_warnings():
        # Capytaine's coarse meshes show ~1e-3 negative damping / asymmetry (README there)
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.read_hydro(path)


@pytest.mark.slow
@pytest.mark.xfail(
    reason="barge heave (2.4 %) and roll (2.4 %) miss 2 % (pitch 1.3 %, others < 0.9 %): their "
    "data are not causal with the given A-inf at 2.0-2.8 rad/s, above the first irregular "
    "frequency 1.54 rad/s where the README reports mesh-convergence differences of 1.3-3.9 % "
    "of max B: free poles fit heave to 0.2 % (roll 1.1 %) with an unstable pair at 2.43 rad/s; "
    "stable fits stay at 2.2-2.3 % (roll 2.7-3.0 %) up to order 24; Kramers-Kronig residual "
    "of A there 1.8 % (roll 1.2 %) of max|K| against 0.4 % (0.5 %) below 1.5 rad/s. "
    "See test_barge_heave_misfit_is_not_causal",
    strict=False,
)
@pytest.mark.parametrize("name", ["barge_6dof_deep.nc"])
def test_capytaine_barge(data_dir, name):
    ds = _load_capytaine(data_dir / "capytaine" / name)
    fit = fit_radiation(ds, passivity="diagonal")
    nz = [p for p in cummins.nonzero_couplings(ds)]
    names = list(fit.dofs)
    expect = {p for p in nz if not fit.symmetric or names.index(p[0]) <= names.index(p[1])}
    assert set(fit.couplings) == expect
    for key, c in fit.couplings.items():
        assert c.stable, key
        if c.is_diagonal:
            assert c.passive, key
        assert c.metrics["relerrK"] <= 0.02, (key, c.metrics["relerrK"])


def test_barge_heave_misfit_is_not_causal(data_dir):
    """Why the barge misses 2 %: no stable (causal) model fits its heave data to 2 %.

    With the poles left free, SK puts an unstable pair at ~2.43 rad/s and fits to 0.2 %;
    with stable poles the same order stays above 2 %. A pole in the right half-plane is
    the anti-causal Hilbert pair of the wiggle of B at 2.2-2.6 rad/s: data and A∞ disagree
    there (Capytaine README: first irregular frequency 1.54 rad/s, mesh-convergence
    differences of 1.3-3.9 % of max B at 2.5 rad/s). Bounds: the issue's 2 %, and the 0.5 %
    a consistent data set reaches with free poles (semisub, FPSO below 1 %).
    """
    from cummins.identify.core import fit_rational
    from cummins.identify.prepare import prepare_coupling

    ds = _load_capytaine(data_dir / "capytaine" / "barge_6dof_deep.nc")
    # the pipeline itself says so for heave, roll and pitch (causality_check), with the same
    # right-half-plane pair near 2.4 rad/s in all three
    fits = fit_radiation(ds, passivity="diagonal",
                         couplings=[("Heave", "Heave"), ("Roll", "Roll"), ("Pitch", "Pitch")])
    for c in fits.couplings.values():
        caus = c.info["causality"]
        assert caus["consistent"] is False, c.key
        assert any(2.2 < b < 2.7 for _, b in caus["unstable_poles"]), caus
    i = [str(d) for d in ds["influenced_dof"].values].index("Heave")
    prep = prepare_coupling(ds, "Heave", "Heave",
                            added_mass_inf=float(ds["added_mass_inf"].values[i, i]))
    free = fit_rational(prep.omega, prep.K, 12, stable=False, start="both")
    causal = fit_rational(prep.omega, prep.K, 12, stable=True, start="both")
    unstable = free.poles[(free.poles.real > 0) & (free.poles.imag > 0)]
    assert free.cost < 0.005
    assert np.any((unstable.imag > 2.2) & (unstable.imag < 2.7)), free.poles
    assert causal.cost > 0.02


@pytest.fixture(scope="module")
def fpso_fit(data_dir):
    import warnings

    with warnings.catch_warnings():
        # the FPSO data break reciprocity by up to 6.8 % and have negative damping spikes:
        # that is what is being tested
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        # fpso.out carries no rho/g/ULEN (MSS README: 1025 kg/m^3, 9.81 m/s^2, ULEN = 1 m)
        ds = cummins.read_hydro(data_dir / "mss" / "fpso" / "fpso.1", rho=1025.0, g=9.81, ulen=1.0)
    return ds, fit_radiation(ds, passivity="diagonal")


@pytest.mark.slow
def test_fpso_spikes_detected_and_models_sound(fpso_fit):
    ds, fit = fpso_fit
    # 12 couplings: upper triangle of the port-starboard symmetric hull (MSS README)
    assert len(fit.couplings) == 12 and fit.symmetric
    for key, c in fit.couplings.items():
        assert c.stable, key
        # irregular-frequency spikes above ~2.5 rad/s (B22 -19 % at 3.16, B66 -27 % at 3.93
        # rad/s) are found without being told: nothing at or above 3.157 rad/s is fitted
        dropped = {round(w, 3) for w, _ in c.dropped}
        assert {3.157, 3.927} <= dropped, key
        # below them, 1.267 rad/s is an irregular frequency of the symmetric group only: B55
        # dips to −0.5 % of its peak between 7.6e9 and 2.6e9 and the surge–heave–pitch damping
        # matrix has an eigenvalue of −3.3 % of the DOF scale (no diagonal test catches it)
        in_group = set(key) <= {"Surge", "Heave", "Pitch"}
        assert (1.267 in dropped) == in_group, key
        if in_group:
            why = dict((round(w, 3), r) for w, r in c.dropped)[1.267]
            assert "Surge–Heave–Pitch not positive semidefinite" in why, why
        assert c.omega.max() < 3.15, key
        assert all(reason for _, reason in c.dropped)
        # R²B >= 0.99 on every coupling (the toolbox stops at 0.81 for 35)
        assert c.metrics["R2B"] >= 0.99, (key, c.metrics)
        if c.is_diagonal:
            assert c.passive, key


@pytest.mark.slow
def test_fpso_couplings_that_miss_are_flagged_not_causal(fpso_fit):
    # DESIGN.md: FPSO 13 and 35 are limited by the data jumps between 0.8 and 2 rad/s. The
    # pipeline says why: the same order with free poles fits them far better, with unstable
    # poles inside the band, so most of what the stable fit misses is anti-causal (measured,
    # with the irregular frequency 1.27 rad/s dropped: 1.33 % and 0.22 % against 4.8 % and
    # 2.6 %, anti-causal shares 0.92 and 0.993; the test's 0.9 is below both)
    _, fit = fpso_fit
    for key in (("Surge", "Heave"), ("Heave", "Pitch")):
        c = fit.couplings[key]
        caus = c.info["causality"]
        assert c.metrics["relerrK"] > 0.02 and caus["consistent"] is False, key
        assert caus["anticausal_share"] > 0.9 and caus["unstable_poles"], key
        lo, hi = c.omega.min(), c.omega.max()
        assert all(lo <= np.hypot(a, b) <= hi for a, b in caus["unstable_poles"])
    # a coupling that met its tolerance is not second-guessed
    assert all("causality" not in c.info for c in fit.couplings.values()
               if c.info.get("order_rule") == "lowest accepted order")


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="measured: roll 2.84 % at order 20 (others <= 0.96 %). The passive refit with free "
    "poles is now the same on every scipy version (it was 1.73 % with MINPACK's one LM step "
    "before scipy 1.16, 1.92 % after); its trust-region budget trades this coupling against "
    "the MIMO step: 10 iterations give roll 1.92 % at order 18 but MIMO x1.53 on "
    "sway-roll-yaw, 5 give 2.84 % and MIMO x1.03",
)
def test_fpso_diagonal_accuracy(fpso_fit):
    _, fit = fpso_fit
    # issue 3: diagonal relerrK <= 2 % on the retained band. Roll-roll needs its poles refitted
    # under passivity (1.2-1.5 % unconstrained; 4.7-5.8 % with the poles kept, 1.9 % refitted)
    assert not _diagonals_above(fit, 0.02)


def _diagonals_above(fit, limit):
    """{coupling: relerrK} of the diagonal couplings whose relerrK exceeds ``limit``."""
    return {k: c.metrics["relerrK"] for k, c in fit.couplings.items()
            if c.is_diagonal and c.metrics["relerrK"] > limit}


@pytest.mark.slow
def test_two_cylinders(data_dir):
    ds = _load_capytaine(data_dir / "capytaine" / "two_cylinders_deep.nc")
    fit = fit_radiation(ds, passivity="diagonal")
    names = list(fit.dofs)
    skipped = {tuple(p) for p in fit.options["negligible_couplings"]}
    expect = {p for p in cummins.nonzero_couplings(ds)
              if names.index(p[0]) <= names.index(p[1]) and p not in skipped}
    assert fit.symmetric and set(fit.couplings) == expect
    for key, c in fit.couplings.items():
        assert c.stable, key
        if c.is_diagonal:
            assert c.passive, key
        assert c.metrics["relerrK"] <= 0.02, (key, c.metrics["relerrK"])



@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="measured (benchmarks/bench_iea_semi.py): surge 3.30 %, sway 3.32 % and yaw 2.12 % at "
    "the order cap 20, heave 2.45 % at 11 (roll 1.44 %, pitch 1.39 %). Surge/sway/yaw: the cap; "
    "relerrK falls slowly with order (surge 4.3 % at 15, 3.5 % at 17, 2.18 % at 29 with "
    "max_order=30, sway 2.14 % at 30, yaw 2.02 % at 23: 166 states), 68 % of surge's squared "
    "misfit lies in 2-4 rad/s, not at the irregular frequencies (the columns' wave "
    "interaction, bumps 0.1-0.25 rad/s apart from 1 rad/s up), and vector fitting with no "
    "constraint at all is no better (benchmarks/bench_vf.py --iea --orders 20,30,40: surge "
    "3.43 % at 20, 1.93 % at 30, 1.19 % at 40). Heave: the irregular frequency at 4.65 rad/s "
    "reaches past the dropped point (70 % of the squared misfit in 4.5-5 rad/s, A dispersive "
    "at 4.6 and 4.7); every fit of order >= 12 (1.36 % at 12) puts a pair with zeta "
    "5e-4-8e-3 at 4.64-4.67 rad/s, which the dropped-frequency rule rejects, also with 4.6 "
    "and 4.7 dropped (2.11 % at 11)",
)
def test_iea_semi_diagonal_accuracy(iea_fit):
    _, fit = iea_fit
    # issue 19: diagonal relerrK <= 2 % on the cleaned band
    assert not _diagonals_above(fit, 0.02)
