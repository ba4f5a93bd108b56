"""Joint A∞ identification on real data with A∞ hidden (WAMIT FPSO and semi-submersible,
Capytaine barge), compared with the value the BEM code computed at ω = ∞.

Tolerances are those of the issue (FPSO: the paper's Table 3 reports 1.5 % and 0.35 % for A33
and A55, the MATLAB toolbox 0.88 %, 13.3 %, 0.31 %). Where the data cannot support a required
figure the test says so as a strict xfail with the measured numbers (not a looser tolerance).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import cummins
from cummins.identify import fit_radiation
from cummins.identify.joint import added_mass_inf_matrix, check_added_mass_inf, fit_coupling_joint

#: WAMIT values for the FPSO (DESIGN.md / issue 4)
FPSO_AINF = {
    ("Heave", "Heave"): 1.72828e8,
    ("Heave", "Pitch"): -3.56657e7,
    ("Pitch", "Pitch"): 3.91537e11,
}


def _read(path, **kw):
    with warnings.catch_warnings():
        # data-quality warnings of the readers (FPSO irregular frequencies) are not under test
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.read_hydro(path, **kw)


def _hide(ds):
    truth = np.asarray(ds["added_mass_inf"].values, dtype=float)
    return ds.drop_vars("added_mass_inf"), truth


@pytest.fixture(scope="module")
def fpso(data_dir):
    # ρ, g and ULEN as printed in fpso.out (tests/data/mss/README.md)
    return _hide(_read(data_dir / "mss" / "fpso" / "fpso.1", rho=1025.0, g=9.81, ulen=1.0))


@pytest.fixture(scope="module")
def fpso_fits(fpso):
    # the user's path (`cummins fit --ainf estimate`): fit_radiation, which fits reciprocal
    # data on their symmetric part
    hydro, _ = fpso
    rfit = fit_radiation(hydro, passivity="diagonal", ainf="estimate", couplings=list(FPSO_AINF))
    return {key: rfit.get(*key) for key in FPSO_AINF}


def _rel(est, true):
    return abs(est - true) / abs(true)


def test_fpso_heave_pitch_within_table3(fpso_fits):
    for key in (("Heave", "Heave"), ("Pitch", "Pitch")):
        fit = fpso_fits[key]
        assert fit.ainf_estimated
        # issue 4: 0.2 % (paper: 1.5 % and 0.35 %)
        assert _rel(fit.added_mass_inf, FPSO_AINF[key]) < 2e-3, key
        # these are well determined (DESIGN.md: ±0.25 % at every order >= 4) and say so
        assert fit.info["ainf_well_determined"], key
        assert fit.stable and fit.passive
        # A33, A55 at the top of the band (2.94 rad/s) are 1.3 % and 1.0 % below A∞ (fpso.1):
        # the estimate lies just beyond the data, from below as for a diagonal A → A∞ − c/ω²
        assert 0.0 < fit.info["ainf_extrapolation"] < 0.03, key


def test_fpso_heave_pitch_coupling(fpso_fits):
    fit = fpso_fits[("Heave", "Pitch")]
    # issue 4: within 3 % (MATLAB toolbox: 13.3 %)
    assert _rel(fit.added_mass_inf, FPSO_AINF[("Heave", "Pitch")]) < 0.03
    # ... but the data do not pin it down: A35 at 2.5 rad/s is still 26 % from A∞ and the
    # estimate swings with order (DESIGN.md); the sensitivity must say so, not hide it, and
    # the range of its variants must hold the true value.
    assert not fit.info["ainf_well_determined"]
    assert fit.info["ainf_relative_spread"] > 0.02
    lo, hi = fit.info["ainf_range"]
    assert lo <= FPSO_AINF[("Heave", "Pitch")] <= hi
    assert fit.stable and fit.passive is None


def test_fpso_estimates_insensitive_to_upper_band_limit(fpso):
    hydro, _ = fpso
    for key in (("Heave", "Heave"), ("Pitch", "Pitch")):
        lo = fit_coupling_joint(hydro, *key, band=(0.0, 2.0)).added_mass_inf
        hi = fit_coupling_joint(hydro, *key, band=(0.0, 3.0)).added_mass_inf
        # issue 4: moves by less than 0.5 % (MSS/Octave: several percent)
        assert abs(lo - hi) / abs(hi) < 5e-3, key


def test_fpso_constraints_exact(fpso_fits):
    for fit in fpso_fits.values():
        assert fit.num[-1] == 0.0 and fit.num.size == fit.order and fit.num[0] != 0.0
        assert fit.D[0, 0] == 0.0
        assert np.all(fit.poles.real < 0)
        assert fit.order_selection["order"][-1] >= fit.order
        assert fit.info["peak_ratio"] <= 3.0  # the order rule's relaxed guard at most


@pytest.fixture(scope="module")
def semisub(data_dir):
    hydro, truth = _hide(
        _read(data_dir / "mss" / "semisub" / "semisub.1", rho=1025.0, g=9.81, ulen=1.0)
    )
    names = [str(d) for d in hydro["influenced_dof"].values]
    fit = fit_radiation(hydro, passivity="diagonal",
                        ainf="estimate", couplings=[(d, d) for d in names])
    return hydro, truth, names, fit


def _relerrK_true(hydro, fit, truth, names):
    i, j = names.index(fit.influenced_dof), names.index(fit.radiating_dof)
    w = fit.omega
    sel = np.isin(hydro["omega"].values, w)
    A = hydro["added_mass"].values[sel, i, j]
    B = hydro["radiation_damping"].values[sel, i, j]
    K = B + 1j * w * (A - truth[i, j])
    return float(np.linalg.norm(K - fit.frequency_response(w)) / np.linalg.norm(K))


@pytest.mark.slow
def test_semisub_models_stable_and_passive(semisub):
    _, _, _, rfit = semisub
    assert rfit.ainf_mode == "estimate"
    assert len(rfit.couplings) == 6
    for fit in rfit.couplings.values():
        assert fit.ainf_estimated and fit.stable and fit.passive, fit.key
        assert fit.num[-1] == 0.0 and fit.D[0, 0] == 0.0


@pytest.mark.slow
def test_semisub_well_determined_diagonals_are_right(semisub):
    # what the flag promises: a diagonal called well determined is within 1 % (issue 4)
    _, truth, names, rfit = semisub
    _print_flags("semisub", rfit, truth, names)
    for (a, _), fit in rfit.couplings.items():
        if fit.info["ainf_well_determined"]:
            k = names.index(a)
            assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, a


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="measured relerrK against the true-A∞ K: surge 2.9 % (A∞ +3.8 %) and yaw 2.6 % "
    "(A∞ -2.3 %), both flagged poorly determined; the others <= 1.5 %",
)
def test_semisub_relerrK_against_true_K(semisub):
    hydro, truth, names, rfit = semisub
    for fit in rfit.couplings.values():
        # issue 4: relerrK against K built from the TRUE A∞ <= 2 %
        assert _relerrK_true(hydro, fit, truth, names) <= 0.02, fit.key


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason=(
        "measured: surge +3.8 %, sway -1.1 %, yaw -2.3 % (heave -0.1 %, roll -0.2 %, pitch "
        "+0.06 %); the semisub data stop at 1.4 rad/s where A is still 9-14 % from A∞. Surge, "
        "sway and yaw are flagged ainf_well_determined=False (spreads 8.5-9.3 %, tail sensitivity "
        "6.4-19 %), the others not (spreads <= 0.8 %, tail <= 1.2 %)"
    ),
)
def test_semisub_every_diagonal_within_one_percent(semisub):
    _, truth, names, rfit = semisub
    for (a, _), fit in rfit.couplings.items():
        k = names.index(a)
        assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, a


@pytest.mark.slow
def test_semisub_matrix_is_positive_definite(semisub):
    _, _, names, rfit = semisub
    M = added_mass_inf_matrix(rfit)
    np.testing.assert_array_equal(M, rfit.added_mass_inf)
    assert check_added_mass_inf(M, names)["positive_definite"]


@pytest.fixture(scope="module")
def barge(data_dir):
    hydro, truth = _hide(_read(data_dir / "capytaine" / "barge_6dof_deep.nc"))
    return (
        hydro,
        truth,
        [str(d) for d in hydro["influenced_dof"].values],
        fit_radiation(hydro, passivity="diagonal", ainf="estimate"),
    )


@pytest.mark.slow
def test_barge_every_coupling(barge):
    hydro, truth, names, rfit = barge
    assert rfit.all_stable and rfit.all_passive
    for (a, b), fit in rfit.couplings.items():
        i, j = names.index(a), names.index(b)
        if i != j:
            # issue 4: off-diagonal within 5 % or flagged as poorly determined
            assert (
                _rel(fit.added_mass_inf, truth[i, j]) < 0.05 or not fit.info["ainf_well_determined"]
            ), (a, b)
    M = added_mass_inf_matrix(rfit)
    assert check_added_mass_inf(M, names)["positive_definite"]


@pytest.mark.slow
def test_barge_heave_roll_pitch_within_one_percent(barge):
    _, truth, names, rfit = barge
    # the modes whose A(ω_max) is within 0.4-3 % of A∞ (tests/data/capytaine/README.md)
    for d in ("Heave", "Roll", "Pitch"):
        k = names.index(d)
        fit = rfit.get(d, d)
        assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, d


def _print_flags(name, rfit, truth, names):
    print(f"\n{name}: A∞ estimate vs BEM, spread over orders/band limits, tail sensitivity")
    for (a, b), fit in rfit.couplings.items():
        i, j = names.index(a), names.index(b)
        inf = fit.info
        print(f"  {a:>12s},{b:<12s} {100 * (fit.added_mass_inf / truth[i, j] - 1):+8.2f} %  "
              f"spread {100 * inf['ainf_relative_spread']:6.2f} %  tail "
              f"{100 * inf['ainf_tail_sensitivity']:6.2f} %  well determined "
              f"{inf['ainf_well_determined']}")


@pytest.mark.slow
def test_barge_well_determined_diagonals_are_right(barge):
    # what the flag promises (issue 4: "says so instead of printing a confident wrong number"):
    # a diagonal called well determined is within the 1 %. Surge, sway and yaw are
    # stable over orders and band limits (spread 0.7-2.2 %) but B is still 25-28 % of its peak
    # at 3 rad/s: the tail sensitivity (~9 %) flags them.
    _, truth, names, rfit = barge
    _print_flags("barge", rfit, truth, names)
    for d in names:
        fit = rfit.get(d, d)
        if fit.info["ainf_well_determined"]:
            k = names.index(d)
            assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, d
    for d in ("Surge", "Sway", "Yaw"):
        assert rfit.get(d, d).info["ainf_tail_sensitivity"] > 0.02, d


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason=(
        "measured against Capytaine's ω = ∞ solution: surge -1.4 %, sway -1.9 %, yaw -1.3 %, all "
        "flagged poorly determined (spreads 0.7-2.2 %, tail sensitivity ~9 %: B is still 25-28 % "
        "of its peak at ω_max = 3 rad/s and A(ω_max) 47 % from A∞); Capytaine's A∞ itself moves "
        "by ~1.5 % on a finer mesh (tests/data/capytaine/README.md)"
    ),
)
def test_barge_surge_sway_yaw_within_one_percent(barge):
    _, truth, names, rfit = barge
    for d in ("Surge", "Sway", "Yaw"):
        k = names.index(d)
        assert _rel(rfit.get(d, d).added_mass_inf, truth[k, k]) < 0.01, d


@pytest.fixture(scope="module")
def supply(data_dir):
    hydro = _read(data_dir / "mss" / "supply" / "supply.mat")
    assert "added_mass_inf" not in hydro  # ShipX strip theory: no A∞ at all
    return hydro, fit_radiation(hydro, passivity="diagonal")  # ainf="auto" must estimate


@pytest.mark.slow
def test_supply_every_coupling_gets_a_model_and_an_ainf(supply):
    hydro, rfit = supply
    assert rfit.ainf_mode == "estimate"
    names = [str(d) for d in hydro["influenced_dof"].values]
    fitted = {tuple(sorted(k, key=names.index)) for k in rfit.couplings}
    want = {tuple(sorted(k, key=names.index)) for k in cummins.nonzero_couplings(hydro)}
    assert fitted == want
    for fit in rfit.couplings.values():
        assert fit.ainf_estimated and np.isfinite(fit.added_mass_inf)
        assert fit.stable, fit.key
        if fit.is_diagonal:
            assert fit.passive, fit.key
        # issue 4: R²A and R²B >= 0.99 on the data band (the fitted points; the dropped ones
        # are listed with their reasons in fit.dropped)
        assert fit.metrics["R2A"] >= 0.99 and fit.metrics["R2B"] >= 0.99, fit.key
    M = added_mass_inf_matrix(rfit)
    assert check_added_mass_inf(M, names)["positive_definite"]
    np.testing.assert_array_equal(M, M.T)


@pytest.fixture(scope="module")
def two_cylinders(data_dir):
    hydro, truth = _hide(_read(data_dir / "capytaine" / "two_cylinders_deep.nc"))
    names = [str(d) for d in hydro["influenced_dof"].values]
    B = hydro["radiation_damping"].values
    peak = np.abs(B).max(axis=0)
    d = np.sqrt(np.outer(np.diag(peak), np.diag(peak)))
    # the diagonals and the strongly coupled pairs (max|B_ij| / sqrt(max B_ii max B_jj) >= 0.3,
    # README: up to 0.75): all 100 non-zero couplings take minutes
    pairs = [
        (a, b)
        for a, b in cummins.nonzero_couplings(hydro)
        if names.index(a) <= names.index(b)
        and (
            a == b
            or peak[names.index(a), names.index(b)] >= 0.3 * d[names.index(a), names.index(b)]
        )
    ]
    return hydro, truth, names, fit_radiation(hydro, passivity="diagonal",
                                              ainf="estimate", couplings=pairs)


@pytest.mark.slow
def test_two_cylinders_offdiagonal_within_5_percent_or_flagged(two_cylinders):
    _, truth, names, rfit = two_cylinders
    assert rfit.all_stable and rfit.all_passive
    n_off = 0
    for (a, b), fit in rfit.couplings.items():
        i, j = names.index(a), names.index(b)
        if i != j:
            n_off += 1
            assert (
                _rel(fit.added_mass_inf, truth[i, j]) < 0.05 or not fit.info["ainf_well_determined"]
            ), (a, b)
    assert n_off >= 4


@pytest.mark.slow
def test_two_cylinders_well_determined_diagonals_are_right(two_cylinders):
    # as for the barge: cyl pitch (+1.9 %, spread 0.9 %) is flagged by its tail sensitivity
    # (B still 51 % of its peak at 4 rad/s)
    _, truth, names, rfit = two_cylinders
    _print_flags("two cylinders", rfit, truth, names)
    for (a, b), fit in rfit.couplings.items():
        if a == b and fit.info["ainf_well_determined"]:
            k = names.index(a)
            assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, a


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="measured against Capytaine's ω = ∞ solution: cyl pitch +1.9 % (spread 0.9 %, tail "
    "sensitivity 9 %: flagged poorly determined); roll -0.9 %, surge +0.35 %, sway -0.6 %, heave "
    "-0.01 %. A(ω_max) is still 16-18 % from A∞ in roll/pitch and the mesh is converged to a few "
    "% only (tests/data/capytaine/README.md)",
)
def test_two_cylinders_diagonals_within_one_percent(two_cylinders):
    _, truth, names, rfit = two_cylinders
    for (a, b), fit in rfit.couplings.items():
        if a == b:
            k = names.index(a)
            assert _rel(fit.added_mass_inf, truth[k, k]) < 0.01, a
