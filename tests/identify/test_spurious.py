"""Spurious resonances (irregular frequencies several samples wide): found, taken out, reported."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import cummins
from cummins.identify import fit_coupling
from cummins.identify.prepare import _coupled_groups, _dofs, prepare_coupling, spurious_for_coupling
from cummins.identify.spurious import SPURIOUS_DROP


def _read(path, **kw):
    with warnings.catch_warnings():
        # the files' own warnings (asymmetry, negative damping) are not what is tested here
        warnings.simplefilter("ignore", cummins.HydroDataWarning)
        return cummins.read_hydro(path, **kw)


def _all_found(ds):
    names = _dofs(ds)
    mask = np.ones(ds.sizes["omega"], bool)
    out = []
    for g in _coupled_groups(ds, names):
        out += spurious_for_coupling(ds, mask, (g[0], g[0]))
    return out


def _scales(ds):
    w = ds["omega"].values
    K = ds["radiation_damping"].values + 1j * w[:, None, None] * (
        ds["added_mass"].values - ds["added_mass_inf"].values)
    return np.abs(np.diagonal(K, axis1=1, axis2=2)).max(axis=0)


#: (ν between two samples [rad/s], ζ, depth at resonance as a fraction of the scale, DOFs it
#: mixes with their shares, phase of the contribution at resonance off the negative real axis)
#: (the cylinder's groups of coupled DOFs: Surge–Pitch and Heave; σ = ζν is 0.2-0.3 of the grid
#: step, as the hemisphere's are 0.13-1.2 of its: narrower ones touch one or two samples and
#: are the excursion rule's)
INJECTED = [
    (1.2125, 0.012, 0.40, {"Surge": 1.0, "Pitch": 0.8}, 20.0),
    (2.0375, 0.006, 0.25, {"Heave": 1.0}, -35.0),
    (2.6125, 0.004, 0.30, {"Surge": 0.7, "Pitch": 1.0}, 10.0),
]
CASE = "cylinder_finite_depth.nc"  # 0.15:0.05:3 rad/s, 15 m of water


def _inject(ds, items, sign=-1.0):
    """Pole pairs p = −ζν + jν(1−ζ²)^½ added to K of every coupling of a group:
    c_kl = sign·depth·σ·e^{jφ}·v_k v_l·sqrt(sc_k sc_l), so that a diagonal's contribution at
    resonance, c/σ, is depth·v_k² of its scale, pointing at φ off the negative real axis (sign
    −1: a dip, as an irregular frequency makes) or off the positive one (sign +1: a peak)."""
    ds = ds.copy(deep=True)
    names = _dofs(ds)
    w = ds["omega"].values
    sc = _scales(ds)
    A = ds["added_mass"].values
    B = ds["radiation_damping"].values
    clean = B + 1j * w[:, None, None] * (A - ds["added_mass_inf"].values)
    for nu, zeta, depth, share, phi in items:
        sg = zeta * nu
        p = -sg + 1j * nu * np.sqrt(1 - zeta**2)
        for a, va in share.items():
            for b, vb in share.items():
                i, j = names.index(a), names.index(b)
                c = (sign * depth * sg * np.exp(1j * np.radians(phi)) * va * vb
                     * np.sqrt(sc[i] * sc[j]))
                t = c / (1j * w - p) + np.conj(c) / (1j * w - np.conj(p))
                B[:, i, j] += t.real
                A[:, i, j] += t.imag / w
    ds["added_mass"].values[:] = A
    ds["radiation_damping"].values[:] = B
    return ds, clean


def test_injected_spurious_resonances_found_and_taken_out(data_dir):
    # known truth: a clean Capytaine cylinder with three dips injected
    ds0 = _read(data_dir / "capytaine" / CASE)
    assert _all_found(ds0) == []  # the clean data have none
    ds, clean = _inject(ds0, INJECTED)
    found = _all_found(ds)
    assert len(found) == len(INJECTED), [(r.omega, r.zeta) for r in found]
    step = 0.05
    for nu, zeta, depth, _, _ in INJECTED:
        r = min(found, key=lambda r: abs(r.omega - nu))
        # recovered from samples 0.05 rad/s apart: ν to 1 % of a step, ζ to 10 %, the depth
        # to 10 % (the clean curves are not exactly polynomial over the window)
        assert abs(r.omega - nu) < 0.01 * step, (r.omega, nu)
        assert r.zeta == pytest.approx(zeta, rel=0.1)
        assert r.depth == pytest.approx(depth, rel=0.1)
    names = _dofs(ds)
    w = ds["omega"].values
    sc = _scales(ds0)
    for key in [("Surge", "Surge"), ("Surge", "Pitch"), ("Heave", "Heave"), ("Pitch", "Pitch")]:
        i, j = names.index(key[0]), names.index(key[1])
        prep = prepare_coupling(ds, *key, added_mass_inf=float(ds["added_mass_inf"].values[i, j]))
        keep = np.isin(w, prep.omega)
        # what is dropped is the core of a dip only: the points where the injected term
        # exceeds the drop threshold (a few per resonance), reported as a spurious resonance
        assert 0 < len(prep.dropped) <= 4 * len(INJECTED), prep.dropped
        assert all("spurious resonance" in why for _, why in prep.dropped)
        # everything else is corrected back to the clean data: within 1 % of the coupling's
        # scale (the local trend's own misfit of the clean curve)
        err = np.abs(prep.K - clean[keep, i, j]) / np.sqrt(sc[i] * sc[j])
        assert err.max() < 0.01, (key, err.max())
        assert prep.corrections and all(c["max_correction"] <= SPURIOUS_DROP
                                        for c in prep.corrections)


#: (ν [grid steps past the last sample], ζ, depth, DOFs, phase): a dip whose centre lies past
#: the data (or too near their end for a window around it), seen only by its tail. Near the end
#: the trend takes up part of a dip's flank and the clean curve's own misfit counts for more:
#: the one-pole fit of the heave dip 2.5 steps before the end leaves 0.093 of the trend's
#: misfit at depth 0.3 and 0.047 at 0.6 (the limit is SPURIOUS_FIT, 0.05), so it is 0.8 here
BEYOND = [(0.6, 0.01, 0.3, {"Surge": 1.0, "Pitch": 0.8}, 20.0),
          (-2.5, 0.008, 0.8, {"Heave": 1.0}, -25.0)]


def _beyond(ds):
    w = ds["omega"].values
    step = float(w[1] - w[0])
    return [(w[-1] + k * step, *rest) for k, *rest in BEYOND], step


def test_spurious_resonance_past_the_last_sample_found_by_its_tail(data_dir):
    # known truth: the clean cylinder with a dip centred 0.6 of a step past its last
    # frequency (Surge–Pitch) and one 2.5 steps before it (Heave: too close to the end for a
    # window of ±6 samples around it)
    ds0 = _read(data_dir / "capytaine" / CASE)
    items, step = _beyond(ds0)
    ds, clean = _inject(ds0, items)
    found = _all_found(ds)
    assert len(found) == len(items), [(r.omega, r.zeta) for r in found]
    for nu, zeta, depth, _, _ in items:
        r = min(found, key=lambda r: abs(r.omega - nu))
        # from one flank only the centre and width are extrapolated: ν to 5 % of a step,
        # ζ and the depth to 20 % (measured: 0.1 %, 1-6 %)
        assert abs(r.omega - nu) < 0.05 * step, (r.omega, nu)
        assert r.zeta == pytest.approx(zeta, rel=0.2)
        assert r.depth == pytest.approx(depth, rel=0.2)
        assert r.beyond == (nu > ds0["omega"].values[-1])
    names = _dofs(ds)
    w = ds["omega"].values
    sc = _scales(ds0)
    for key in [("Surge", "Surge"), ("Surge", "Pitch"), ("Heave", "Heave")]:
        i, j = names.index(key[0]), names.index(key[1])
        prep = prepare_coupling(ds, *key, added_mass_inf=float(ds["added_mass_inf"].values[i, j]))
        keep = np.isin(w, prep.omega)
        err = np.abs(prep.K - clean[keep, i, j]) / np.sqrt(sc[i] * sc[j])
        assert err.max() < 0.01, (key, err.max())
        # what is dropped is what the reasons say: the core of a dip, or where the dip makes a
        # diagonal damping of the injected data negative (the heave dip does, at 2.4-3 rad/s)
        B = ds["radiation_damping"].values
        neg = w[np.any(np.diagonal(B, axis1=1, axis2=2) < 0, axis=1)]
        for x, why in prep.dropped:
            assert ("spurious resonance" in why or (
                "negative diagonal damping" in why and x in neg)), (x, why)


def test_a_peak_past_the_last_sample_is_kept(data_dir):
    # the same as peaks: a physical resonance just past the data is not taken out
    ds0 = _read(data_dir / "capytaine" / CASE)
    items, _ = _beyond(ds0)
    ds, _ = _inject(ds0, items, sign=+1.0)
    assert _all_found(ds) == []


def test_a_narrow_peak_is_physics_and_kept(data_dir):
    # the same resonances as peaks (a moonpool or gap mode radiates more at resonance): none is
    # taken for a spurious one
    ds0 = _read(data_dir / "capytaine" / CASE)
    ds, _ = _inject(ds0, INJECTED, sign=+1.0)
    assert _all_found(ds) == []


def test_real_moonpool_piston_mode_is_kept(data_dir):
    ds = _read(data_dir / "hams_moonpool" / "Buoy.1", rho=1025, g=9.81, ulen=1)
    assert "added_mass_inf" not in ds
    ds = ds.assign(added_mass_inf=ds["added_mass"].isel(omega=-1))
    assert _all_found(ds) == []


@pytest.mark.parametrize("path", [
    "mss/semisub/semisub.1", "mss/fpso/fpso.1", "capytaine/two_cylinders_deep.nc",
    "capytaine/barge_6dof_deep.nc", "bemio/rm3nemoh.h5",
])
def test_none_in_the_shared_data(data_dir, path):
    kw = {"rho": 1025, "g": 9.81, "ulen": 1} if "fpso" in path else {}
    ds = _read(data_dir / path, **kw)
    assert _all_found(ds) == []


def _sphere(data_dir):
    return _read(data_dir / "wec_sim_sphere" / "sphere.1", rho=1000, g=9.80665, ulen=1)


def test_wamit_hemisphere_without_irregular_frequency_removal(data_dir):
    ds = _sphere(data_dir)
    found = _all_found(ds)
    heave = sorted(round(r.omega, 2) for r in found if r.strongest == "Heave–Heave")
    surge = sorted(round(r.omega, 2) for r in found if r.strongest == "Surge–Surge")
    assert heave == [5.02, 7.41, 9.25]  # README: interior eigenfrequencies of the hemisphere
    # README: 6.22 and 8.34 rad/s, and negative damping from 9.9 rad/s up, where the tail of
    # the next one (centre 10.03 rad/s, half a step past the last sample) reaches into the data
    assert surge == [6.22, 8.34, 10.03]
    assert [r.beyond for r in found if r.strongest == "Surge–Surge"] == [False, False, True]
    # measured: ζ 0.0013-0.0106, 4-32° off the negative real axis
    assert all(r.zeta < 0.011 and 180 - abs(r.angle) < 40 for r in found)
    # heave: before, the fit spent a ζ ≈ 0.003 pole pair on the dip at 5.02 rad/s and missed
    # the tolerance (4.1 %); with the resonances taken out it meets it without any lightly
    # damped pole
    fit = fit_coupling(ds, "Heave", "Heave")
    assert fit.metrics["relerrK"] <= 0.01
    p = fit.poles
    assert not np.any((-p.real / np.abs(p)) < 0.02), p
    rec = fit.info["spurious_resonances"]
    assert [round(r["omega"], 2) for r in rec] == heave
    reasons = [why for _, why in fit.dropped if "spurious resonance" in why]
    assert reasons and all("irregular frequency" in r for r in reasons)


def test_wild_points_none_and_keep_points(data_dir):
    ds = _sphere(data_dir)
    w = ds["omega"].values
    a33 = float(ds["added_mass_inf"].values[2, 2])
    raw = prepare_coupling(ds, "Heave", "Heave", added_mass_inf=a33, wild_points="none")
    assert raw.corrections == () and raw.dropped == ()
    auto = prepare_coupling(ds, "Heave", "Heave", added_mass_inf=a33)
    core = [x for x, why in auto.dropped if "spurious resonance" in why]
    kept = prepare_coupling(ds, "Heave", "Heave", added_mass_inf=a33, keep_points=core[:1])
    assert core[0] in kept.omega and core[0] not in auto.omega
    assert np.isin(w, kept.omega).sum() == np.isin(w, auto.omega).sum() + 1


def test_report_says_what_was_taken_out(data_dir):
    from cummins.report import _coupling_figure

    ds = _sphere(data_dir)
    fit = fit_coupling(ds, "Heave", "Heave")
    html = _coupling_figure(ds, fit, "Heave–Heave")
    for r in fit.info["spurious_resonances"]:
        assert f"A spurious resonance at {r['omega']:.4g} rad/s" in html
    assert "irregular frequency" in html


# --------------------------------------------------------------------------------------------
# DOFs that radiate nothing, and negative damping that clusters


@pytest.mark.parametrize(("path", "kw", "noise"), [
    ("wec_sim_sphere/sphere.1", {"rho": 1000, "g": 9.80665, "ulen": 1}, {"Roll", "Pitch", "Yaw"}),
    ("bemio/rm3nemoh.h5", {}, {"Yaw"}),
    ("nemoh/sphere_v3.0.2", {}, {"Yaw"}),
    ("mss/fpso/fpso.1", {"rho": 1025, "g": 9.81, "ulen": 1}, set()),
    ("mss/semisub/semisub.1", {}, set()),
    ("capytaine/barge_6dof_deep.nc", {}, set()),
    ("hams_moonpool/Buoy.1", {"rho": 1025, "g": 9.81, "ulen": 1}, set()),
])
def test_dofs_that_radiate_nothing(data_dir, path, kw, noise):
    from cummins.identify.prepare import NEGLIGIBLE_DOF, noise_dofs
    from cummins.identify.radiation import negligible_couplings

    ds = _read(data_dir / path, **kw)
    found = noise_dofs(ds)
    # a hemisphere rotating about its centre and an axisymmetric float yawing move no water:
    # their radiation is BEM noise, 1e-11 to 1.4e-5 of the body's scale; the weakest physical
    # DOF here (FPSO roll) is 6.8e-3
    assert set(found) == noise
    assert all(v <= NEGLIGIBLE_DOF for v in found.values())
    neg = set(negligible_couplings(ds))
    for d in noise:
        assert (d, d) in neg and all((d, x) in neg for x in _dofs(ds))
    assert not any((d, d) in neg for d in _dofs(ds) if d not in noise)
    # negligible=0 fits everything there is: no DOF is skipped
    assert not any(a == b for a, b in negligible_couplings(ds, tolerance=0.0))


def test_rm3_float_is_not_sunk_by_its_noise_yaw(data_dir):
    # Nemoh RM3 float (Nemoh v2, no irregular-frequency removal): its yaw (1.4e-5 of the body's
    # scale) dipped to -9 % of its own peak, which the negative-damping rule took for
    # irregular frequencies in every coupling and then refused the whole body for dropping a
    # majority (FitError, exit 4, for every coupling)
    from cummins.identify.prepare import irregular_frequencies

    ds = _read(data_dir / "bemio" / "rm3nemoh.h5")
    cut, flagged = irregular_frequencies(ds)
    assert not any("Yaw" in why for _, why in flagged)
    assert cut is None and len(flagged) == 2  # B44 -82 % at 2.31, B11 -9 % at 2.54 rad/s
    fit = fit_coupling(ds, "Roll", "Sway")
    assert fit.stable and len(fit.dropped) <= 3


def test_metrics_of_corrected_data_recomputed_from_the_file_and_the_records(data_dir):
    # the relerrK printed for a coupling whose data were corrected is measured against the
    # corrected data; rebuilt here from the raw file and the recorded poles and residues only
    ds = _sphere(data_dir)
    fit = fit_coupling(ds, "Heave", "Heave")
    w = fit.omega
    raw = ds.sel(influenced_dof="Heave", radiating_dof="Heave")
    keep = np.isin(ds["omega"].values, w)
    K = (raw["radiation_damping"].values[keep]
         + 1j * w * (raw["added_mass"].values[keep] - fit.added_mass_inf))
    for r in fit.info["spurious_resonances"]:
        p = -r["sigma"] + 1j * r["omega"]
        c = complex(*r["residue"])
        K = K - (c / (1j * w - p) + np.conj(c) / (1j * w - np.conj(p)))
    kh = fit.frequency_response(w)
    assert float(np.linalg.norm(K - kh) / np.linalg.norm(K)) == pytest.approx(
        fit.metrics["relerrK"], rel=1e-9)
    # and against the raw data the same model misses by more: the spurious resonances
    # are not in it
    K_raw = (raw["radiation_damping"].values[keep]
             + 1j * w * (raw["added_mass"].values[keep] - fit.added_mass_inf))
    assert np.linalg.norm(K_raw - kh) / np.linalg.norm(K_raw) > 2 * fit.metrics["relerrK"]


def test_hemisphere_surge_with_the_resonance_past_its_data(data_dir):
    # the tail of an irregular frequency half a step past the last sample (10.03 rad/s) made
    # surge's model rise past the band by 8 % of max|K| (order 9); taken out, the fit meets
    # every requirement. Checked here on the model's own response, not the fit's figure:
    # past ω_max, |K̂(jω)| never climbs above where it leaves the data by more than the 5 % of
    # max|K| that the order rule allows (a resonance past the band)
    ds = _sphere(data_dir)
    fit = fit_coupling(ds, "Surge", "Surge")
    assert fit.info["requirements_met"], fit.info["requirements_not_met"]
    assert any(r["beyond_data"] for r in fit.info["spurious_resonances"])
    w = ds["omega"].values
    kmax = float(_scales(ds)[0])  # max|K_11(jω)| of the data
    past = np.abs(fit.frequency_response(np.geomspace(w[-1], 100 * w[-1], 4000)))
    assert np.max(past - past[0]) <= 0.05 * kmax
