"""Issue 19: identification that holds on data nobody tuned it to."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import cummins
from cummins import fit_radiation
from cummins.identify import core, order


def _capytaine(path):
    with warnings.catch_warnings():
        # Capytaine's coarse meshes show ~1e-3 negative damping / asymmetry (README there)
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.read_hydro(path)


def test_a_coupling_that_meets_nothing_still_gets_a_model(data_dir, monkeypatch):
    # A peak guard no model can meet (max|K̂| <= 0.5 max|K|: every fit that goes near the data
    # exceeds it) used to raise FitError for the whole vessel. Now each coupling gets its best
    # stable (diagonal: certified passive) candidate, flagged with the reason.
    monkeypatch.setattr(order, "GUARD_FACTOR", 0.5)
    monkeypatch.setattr(order, "RELAXED_GUARD_FACTOR", 0.5)
    monkeypatch.setattr(core, "GUARD_FACTOR", 0.5)
    ds = _capytaine(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    fit = fit_radiation(ds, passivity="diagonal", max_order=6)
    assert fit.couplings
    for key, c in fit.couplings.items():
        assert c.stable and np.all(c.poles.real < 0), key
        if c.is_diagonal:
            assert c.passive is True, key
        assert c.info["requirements_met"] is False, key
        why = c.info["requirements_not_met"]
        assert any("peak guard" in r for r in why), why
        # the reason carries the model's own number, which does break the bound
        assert c.info["peak_ratio"] > 0.5
        assert "peak guard not met" in c.info["order_rule"]


def test_joint_ainf_coupling_that_meets_nothing_still_gets_a_model(data_dir, monkeypatch):
    # The same with A∞ identified jointly (the data's A∞ hidden): the joint search used to
    # raise FitError for the whole body when no order was within the guard (a HAMS file with
    # three frequencies); now each coupling gets its least-peaking stable candidate.
    from cummins.identify import joint

    monkeypatch.setattr(joint, "GUARD_FACTOR", 0.5)
    monkeypatch.setattr(joint, "RELAXED_GUARD_FACTOR", 0.5)
    monkeypatch.setattr(core, "GUARD_FACTOR", 0.5)
    ds = _capytaine(data_dir / "capytaine" / "cylinder_heave_deep.nc")
    fit = fit_radiation(ds.drop_vars("added_mass_inf"), max_order=4, passivity="diagonal")
    assert fit.couplings and fit.ainf_mode != "data"
    for key, c in fit.couplings.items():
        assert c.ainf_estimated and np.isfinite(c.added_mass_inf), key
        assert c.stable and np.all(c.poles.real < 0), key
        if c.is_diagonal:
            assert c.passive is True, key
        assert c.info["requirements_met"] is False, key
        assert "peak guard not met" in c.info["order_rule"]
        assert c.info["peak_ratio"] > 0.5


def test_requirements_met_agrees_with_the_metrics(data_dir):
    ds = _capytaine(data_dir / "capytaine" / "cylinder_finite_depth.nc")
    fit = fit_radiation(ds, passivity="diagonal")
    for key, c in fit.couplings.items():
        err = c.metrics["relerrK"]
        why = c.info["requirements_not_met"]
        assert c.info["requirements_met"] is (not why), key
        assert (err > 0.01) == any(r.startswith("relerrK") for r in why), (key, err, why)
        # "not causal" is only said of a coupling that missed its tolerance (issue 17: heave
        # of a held-out hull was called not causal although it met the tolerance)
        if (c.info.get("causality") or {}).get("consistent") is False:
            assert err > 0.01, key


def _inject(ds, rng, count):
    """Irregular-frequency-like excursions at ``count`` chosen interior frequencies: the
    whole radiation solution at that frequency is off, ΔK = c v vᵀ (each DOF's share v,
    scaled by sqrt(max|K_ii| max|K_jj|)), |c| 5-30 % (irregular spikes are 5-30 % of the peak
    damping, MSS README; 4-23 % on the IEA semi) with both B and ωA moved (phase 30-60° off
    the axes), as in WAMIT runs without irregular-frequency removal."""
    ds = ds.copy(deep=True)
    w = ds["omega"].values
    n = ds.sizes["influenced_dof"]
    A = ds["added_mass"].values
    B = ds["radiation_damping"].values
    K = B + 1j * w[:, None, None] * (A - ds["added_mass_inf"].values)
    sc = np.abs(np.diagonal(K, axis1=1, axis2=2)).max(axis=0)
    inj = np.sort(rng.choice(np.arange(3, w.size - 3)[::4], size=count, replace=False))
    sizes = {}
    for m in inj:
        v = rng.normal(size=n)
        v /= np.abs(v).max()
        c = rng.uniform(0.05, 0.3) * np.exp(1j * (rng.uniform(np.pi / 6, np.pi / 3)
                                                   + np.pi / 2 * rng.integers(4)))
        dK = c * np.outer(v, v) * np.sqrt(np.outer(sc, sc))
        B[m] += dK.real
        A[m] += dK.imag / w[m]
        sizes[float(w[m])] = np.abs(np.diagonal(dK)) / sc
    ds["added_mass"].values[:] = A
    ds["radiation_damping"].values[:] = B
    return ds, sizes


@pytest.mark.parametrize("name", ["barge_6dof_deep.nc", "two_cylinders_deep.nc",
                                  "cylinder_finite_depth.nc"])
def test_injected_excursions_are_found_and_little_else(data_dir, name):
    # known truth: clean Capytaine data, excursions injected at chosen frequencies; issue 19
    # asks recall >= 95 % and <= 1 % of the clean points dropped, by the data preparation of
    # every diagonal coupling (what the fit is given)
    from cummins.identify.prepare import noise_dofs, prepare_coupling

    ds0 = _capytaine(data_dir / "capytaine" / name)
    names = [str(d) for d in ds0["influenced_dof"].values]
    # DOFs that radiate nothing (the two cylinders' yaw, 1e-32 of their bodies' scale) are
    # not fitted, so no cleaning is asked of them
    noise = set(noise_dofs(ds0))
    rng = np.random.default_rng(19)
    found = injected = false = clean = 0
    for _ in range(6):
        ds, sizes = _inject(ds0, rng, 4)
        w = ds["omega"].values
        for k, d in enumerate(names):
            if d in noise:
                continue
            ainf = float(ds["added_mass_inf"].values[k, k])
            prep = prepare_coupling(ds, d, d, added_mass_inf=ainf)
            dropped = {x for x, _ in prep.dropped}
            # recall where the excursion is of the size the cleaning is for in this DOF (5 %
            # of its scale and up; v spreads each over the DOFs, some get almost none)
            inj = {x for x, sz in sizes.items() if sz[k] >= 0.05}
            found += len(inj & dropped)
            injected += len(inj)
            false += len(dropped - set(sizes))
            clean += w.size - len(sizes)
            for x, why in prep.dropped:
                assert why, x
    assert found >= 0.95 * injected, (found, injected)
    assert false <= 0.01 * clean, (false, clean)


@pytest.mark.slow
def test_iea_semi_irregular_frequencies_dropped(iea_fit):
    ds, fit = iea_fit
    w = ds["omega"].values
    step = float(np.median(np.diff(w)))
    for key, c in fit.couplings.items():
        dropped = {round(x, 2) for x, _ in c.dropped}
        # B11, B66 (and A) jump at 4.35 rad/s, B44/B55 at 4.15: bad in both symmetry groups
        assert {4.15, 4.35} <= dropped, (key, sorted(dropped))
        reasons = dict((round(x, 2), r) for x, r in c.dropped)
        assert "irregular frequency" in reasons[4.35]
        assert c.stable and np.all(c.poles.real < 0), key
        # no lightly damped pole at a frequency that was dropped
        p = c.poles
        zeta = -p.real / np.abs(p)
        for x, _ in c.dropped:
            near = np.abs(np.abs(p.imag) - x) < step / 2
            assert not np.any(near & (zeta < 0.01)), (key, x, p[near])
        assert c.info["metrics_all_band"]["points"] == w.size
    # heave (4.65 rad/s) is its own symmetry group's: only surge-heave-pitch drops it
    assert 4.65 in {round(x, 2) for x, _ in fit.couplings[("Heave", "Heave")].dropped}


def test_non_reciprocal_inter_body_terms_are_called_that_and_fail_loudly(data_dir):
    # issue 19 (two-body WAMIT case): non-reciprocal inter-body damping made the matrix test
    # drop 218 of 260 frequencies as "irregular frequency". Here: the two cylinders with
    # B(cyl1 heave, cyl2 heave) = 2.5 and B(cyl2 heave, cyl1 heave) = 0.5 sqrt(B_ii B_jj)
    # above 0.3 rad/s: the symmetric part (1.5) is not positive semidefinite, as there.
    from cummins.identify.prepare import irregular_frequencies, prepare_coupling

    ds = _capytaine(data_dir / "capytaine" / "two_cylinders_deep.nc").copy(deep=True)
    names = [str(d) for d in ds["influenced_dof"].values]
    i, j = names.index("cyl1__Heave"), names.index("cyl2__Heave")
    B = ds["radiation_damping"].values
    w = ds["omega"].values
    hi = w > 0.3
    g = np.sqrt(np.abs(B[hi, i, i] * B[hi, j, j]))
    B[hi, i, j] = 2.5 * g
    B[hi, j, i] = 0.5 * g
    ds["radiation_damping"].values[:] = B
    _, flagged = irregular_frequencies(ds)
    matrix = [r for _, r in flagged if r.startswith("damping matrix")]
    assert matrix
    assert all("not reciprocal" in r and "not an irregular frequency" in r for r in matrix)
    with pytest.raises(cummins.FitError, match="a majority"):
        k = names.index("cyl1__Heave")
        prepare_coupling(ds, "cyl1__Heave", "cyl1__Heave",
                         added_mass_inf=float(ds["added_mass_inf"].values[k, k]))


@pytest.mark.slow
def test_iea_semi_poles_bounded_and_kernel_in_time(iea_fit):
    from cummins.identify.order import POLE_BOUND
    from cummins.kernels import compare_kernels, tail_coefficient

    ds, fit = iea_fit
    for key, c in fit.couplings.items():
        assert np.abs(c.poles).max() <= POLE_BOUND * c.band[1], key
    # K̂(t) against K(t) of the data with the tail β/ω² of eq. (29), t = 0 included. The
    # tolerance is what the frequency-domain misfit allows: |K(t) − K̂(t)| <= (2/π) ∫ |ΔB| dω,
    # and by Cauchy–Schwarz over the band ∫ |ΔB| <= relerrK ‖K‖₂ sqrt(Ω), i.e. relative to
    # K(0) ≈ (2/π) ∫ B dω a factor c = ‖K‖₂ sqrt(Ω) / ∫ B dω (RMS over mean, >= 1 for a
    # peaked B) times relerrK on every frequency of the band; plus the tail's share of K(0),
    # (2/π) β/ω_max over K(0), an estimate the model need not follow.
    t = np.linspace(0.0, 60.0, 1201)
    cmp = compare_kernels(fit, ds, t, tail=True)
    w = ds["omega"].values
    B = ds["radiation_damping"].values
    beta = tail_coefficient(w, B)
    for key, c in fit.couplings.items():
        if not c.is_diagonal:
            continue
        sel = dict(influenced_dof=key[0], radiating_dof=key[1])
        K = cmp["K"].sel(**sel).values
        Kh = cmp["K_hat"].sel(**sel).values
        k = list(fit.dofs).index(key[0])
        tail_share = abs(2.0 / np.pi * beta[k, k] / w.max()) / abs(K[0])
        Kw = B[:, k, k] + 1j * w * (ds["added_mass"].values[:, k, k]
                                     - ds["added_mass_inf"].values[k, k])
        spread = np.sqrt(np.trapezoid(np.abs(Kw) ** 2, w) * (w.max() - w.min())) / np.trapezoid(
            B[:, k, k], w)
        tol = spread * c.info["metrics_all_band"]["relerrK"] + tail_share
        err = np.abs(K - Kh).max() / np.abs(K).max()
        assert err <= tol, (key, err, tol)
        assert abs(Kh[0] - K[0]) <= tol * abs(K[0]), (key, Kh[0] / K[0], tol)


def test_keep_points_overrule_the_automatic_rules(data_dir):
    from cummins.identify.prepare import prepare_coupling

    ds0 = _capytaine(data_dir / "capytaine" / "cylinder_finite_depth.nc")
    ds, sizes = _inject(ds0, np.random.default_rng(7), 2)
    k = [str(d) for d in ds["influenced_dof"].values].index("Surge")
    ainf = float(ds["added_mass_inf"].values[k, k])
    auto = {x for x, _ in prepare_coupling(ds, "Surge", "Surge", added_mass_inf=ainf).dropped}
    hit = sorted(auto & set(sizes))
    assert hit
    kept = prepare_coupling(ds, "Surge", "Surge", added_mass_inf=ainf, keep_points=hit[:1])
    assert hit[0] not in {x for x, _ in kept.dropped}
    assert np.any(np.isclose(kept.omega, hit[0]))


@pytest.mark.slow
def test_iea_semi_symmetry_zero_couplings_skipped(iea_fit):
    from cummins.identify.radiation import NEGLIGIBLE_COUPLING

    _, fit = iea_fit
    # three-fold symmetry: these four are 1.3e-3 to 4.4e-3 of sqrt(max|K_ii| max|K_jj|)
    skipped = {tuple(p) for p in fit.options["negligible_couplings"]}
    assert skipped == {("Surge", "Heave"), ("Sway", "Yaw"), ("Heave", "Pitch"), ("Roll", "Yaw")}
    assert all(0 < s <= NEGLIGIBLE_COUPLING for s in fit.options["negligible_strengths"])
    assert not skipped & set(fit.couplings)


def test_too_few_frequencies_are_said_before_the_fit(data_dir):
    # a HAMS run with two or three wave frequencies gave models with relerrK 34-100 % and no
    # word on why; with fewer than MIN_FREQUENCIES in the band the fit says so first, and still
    # returns a stable model for every coupling (the CLI writes it and exits 1)
    from cummins.identify.radiation import MIN_FREQUENCIES

    ds0 = _capytaine(data_dir / "capytaine" / "cylinder_finite_depth.nc")
    ds = ds0.isel(omega=slice(0, None, 12))  # 5 of its 58 frequencies
    assert ds.sizes["omega"] < MIN_FREQUENCIES
    with pytest.warns(cummins.HydroDataWarning, match=f"only {ds.sizes['omega']} wave freq"):
        fit = fit_radiation(ds, couplings=[("Heave", "Heave")], workers=1)
    assert fit.all_stable
    # a band that holds few of them is said as well; the whole band is not
    w = ds0["omega"].values
    with pytest.warns(cummins.HydroDataWarning, match="only 6 wave frequencies"):
        fit_radiation(ds0, couplings=[("Heave", "Heave")], band=(w[0], w[5]), workers=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", cummins.HydroDataWarning)
        fit_radiation(ds0, couplings=[("Heave", "Heave")], workers=1)


def test_a_dof_whose_damping_is_noise_says_nothing_of_irregular_frequencies(data_dir):
    # Nemoh's verification cylinder (LHEEA): yaw damping at 1e-10 of the body's scale and of
    # alternating sign, beside a spurious yaw added mass of 1.3-2.7e-4 of it (so yaw is not a
    # DOF that radiates nothing by the added-mass ratio): its negative values dropped 22 of
    # the 40 frequencies of every coupling and the fit ended in an error. Here the semisub's
    # yaw is made like that one; the frequencies dropped for the other DOFs must not change.
    from cummins.identify.prepare import irregular_frequencies, noise_dofs, prepare_coupling

    ds0 = cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")
    ds = ds0.copy(deep=True)
    k = 5  # Yaw
    A, B = ds["added_mass"].values, ds["radiation_damping"].values
    w = ds["omega"].values
    A[:, k, :] = A[:, :, k] = 0.0
    B[:, k, :] = B[:, :, k] = 0.0
    # added mass 2e-4 of the body's strongest translation, rotated by L² (noise_dofs' scale)
    L2 = (A[:, :3, :3].max() / ds.attrs.get("rho", 1025.0)) ** (2 / 3)
    A[:, k, k] = 2e-4 * np.abs(np.diagonal(A[:, :3, :3], axis1=1, axis2=2)).max() * L2
    B[:, k, k] = 1e-10 * B[:, :3, :3].max() * L2 * np.where(np.arange(w.size) % 2, 1.0, -1.0)
    ds["added_mass_inf"].values[k, :] = ds["added_mass_inf"].values[:, k] = 0.0
    ds["added_mass_inf"].values[k, k] = A[-1, k, k]
    assert "Yaw" not in noise_dofs(ds) and "Yaw" in noise_dofs(ds, damping_only=True)
    assert irregular_frequencies(ds) == irregular_frequencies(ds0.drop_sel(
        influenced_dof="Yaw", radiating_dof="Yaw"))
    for d in ("Surge", "Heave", "Pitch"):
        i = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"].index(d)
        ainf = float(ds["added_mass_inf"].values[i, i])
        assert (prepare_coupling(ds, d, d, added_mass_inf=ainf).dropped
                == prepare_coupling(ds0, d, d, added_mass_inf=ainf).dropped), d
