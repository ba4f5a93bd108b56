"""Fast MIMO passivity enforcement by residue perturbation (issue 16).

Known truth first (the 2-DOF constructions of ``passivity_cases``, whose violation band is
known from polynomial roots), then the shared vessels through ``passivity="mimo"``'s step.
Every verdict of the exact test is checked against a dense eigenvalue scan of K̂ + K̂^H.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from passivity_cases import (
    DOFS,
    GAIN,
    P1,
    POLES,
    Q,
    coupling,
    model_with,
    two_dof_fit,
)

from cummins.errors import ModelError
from cummins.identify.perturb import perturb_residues
from cummins.models import RadiationFit
from cummins.realize import radiation_model
from cummins.validate.passivity import (
    check_passivity,
    siso_passivity,
)

IEA = (Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "iea15_umainesemi"
       / "IEA-15-240-RWT-UMaineSemi.1")


#: Dense scans: the exact test calls a negative eigenvalue shallower than 1e-10 of the
#: DOF-scaled peak roundoff (RTOL), and evaluating a realisation carries ~1e-14…1e-12 of it;
#: a scan that agrees with "passive" stays above -1e-9 of the scaled peak.
SCAN_FLOOR = 1e-9


def scaled_min_eig(model, w):
    """Smallest eigenvalue of S (K̂ + K̂^H) S on w, S = diag(max_w |K̂_ii|)^(-1/2)."""
    H = model.frequency_response(w)
    p = np.abs(np.diagonal(H, axis1=1, axis2=2)).max(axis=0)
    p[p <= 0] = 1.0  # a DOF without couplings (the two cylinders' yaw): K̂ = 0 there
    s = 1.0 / np.sqrt(p)
    Hs = s[None, :, None] * H * s[None, None, :]
    return np.linalg.eigvalsh(Hs + np.conj(np.swapaxes(Hs, 1, 2)))[:, 0]


def per_coupling_response(fit, w):
    """K̂(jω) assembled from each coupling's num/den (not from any realisation)."""
    nd = len(fit.dofs)
    H = np.zeros((w.size, nd, nd), dtype=complex)
    for a, i in enumerate(fit.dofs):
        for b, j in enumerate(fit.dofs):
            cf = fit.get(i, j)
            if cf is not None:
                H[:, a, b] = np.polyval(cf.num, 1j * w) / np.polyval(cf.den, 1j * w)
    return H


def distinct_pole_fit() -> RadiationFit:
    """Surge-pitch with the cross coupling on other poles than the diagonals (as independent
    per-coupling fits have them) and strong enough to make the whole model non-passive
    (band 0.58-1.03 rad/s, 33 % of the DOF-scaled peak deep)."""
    den = np.real(np.poly(POLES))
    den2 = np.real(np.poly(POLES * np.array([1.15, 1.15, 0.9, 0.9])))
    g1, g2 = GAIN["Surge"], GAIN["Pitch"]
    cf = {
        ("Surge", "Surge"): coupling("Surge", "Surge", model_with(g1 * P1, den), den),
        ("Pitch", "Pitch"): coupling("Pitch", "Pitch", model_with(g2 * P1, den), den),
        ("Surge", "Pitch"): coupling("Surge", "Pitch", model_with(np.sqrt(g1 * g2) * 0.5 * Q, den2),
                                       den2),
    }
    return RadiationFit(couplings=cf, dofs=DOFS, added_mass_inf=np.zeros((2, 2)), symmetric=True)


def _check_structure(new, old):
    for cf in new.couplings.values():
        assert cf.stable and np.all(cf.poles.real < 0)
        assert cf.num[-1] == 0.0  # zero at s = 0 (Table 2, property 1)
        scale = np.abs(cf.C).sum() * np.abs(cf.B).sum() / np.abs(cf.poles).min()
        assert abs((cf.C @ np.linalg.solve(cf.A, cf.B))[0, 0]) < 1e-9 * scale
        if cf.is_diagonal:
            assert cf.passive and (cf.C @ cf.B)[0, 0] > 0  # relative degree one
        elif "compact" not in cf.info:
            # an off-diagonal coupling keeps its poles and its states (unless its group was
            # re-fitted with common poles)
            np.testing.assert_array_equal(cf.A, old[cf.key].A)
            np.testing.assert_array_equal(cf.B, old[cf.key].B)


@pytest.mark.parametrize("make", [lambda: two_dof_fit(P1, P1, Q), distinct_pole_fit],
                         ids=["common-poles", "distinct-poles"])
def test_known_band_made_passive_with_the_same_states(make):
    fit = make()
    before = check_passivity(fit)
    assert not before.passive  # the construction violates (test_mimo_passivity)
    res = perturb_residues(fit)
    assert res.changed and res.passive
    after = check_passivity(res.fit)
    assert after.passive
    m0, m1 = radiation_model(fit), radiation_model(res.fit)
    assert m1.n_states == m0.n_states  # residues move, states do not
    w = np.geomspace(1e-3, 1e2, 20001)
    assert scaled_min_eig(m1, w).min() > -SCAN_FLOOR
    # the same model from the per-coupling num/den (independent of the realisations)
    H = m1.frequency_response(w)
    np.testing.assert_allclose(per_coupling_response(res.fit, w), H, rtol=0,
                               atol=1e-8 * np.abs(H).max())
    np.testing.assert_allclose(H[:, 0, 1], H[:, 1, 0], rtol=1e-12, atol=0)  # reciprocity
    _check_structure(res.fit, fit)
    # a violation of depth d (relative to the DOF-scaled peak: 11 % and 33 % here) is
    # repaired by changes of that order, not by rewriting the model (measured 0.03-0.06 and
    # 0-0.24)
    for key, cf in res.fit.couplings.items():
        assert cf.info["mimo_passivity"]["relative_change"] < 1.5 * abs(before.margin), key


def test_diagonal_takes_terms_on_the_cross_coupling_states():
    fit = distinct_pole_fit()
    res = perturb_residues(fit)
    m = radiation_model(res.fit)
    shared = {k: cf.info.get("mimo_shared_states") for k, cf in res.fit.couplings.items()}
    assert shared[("Surge", "Surge")] and shared[("Pitch", "Pitch")]
    # the terms of K̂_ii on the cross coupling's poles are realised on that coupling's states
    assert set(m.info["composite"]) == {"Surge,Surge", "Pitch,Pitch"}
    n_cross = fit[("Surge", "Pitch")].order
    for key in (("Surge", "Surge"), ("Pitch", "Pitch")):
        assert res.fit[key].order == fit[key].order + n_cross
        assert siso_passivity(res.fit[key].num, res.fit[key].den).passive


def test_passive_input_comes_back_unchanged():
    fit = two_dof_fit(P1, P1, 0.9 * P1)
    assert check_passivity(fit).passive
    res = perturb_residues(fit)
    assert not res.changed and res.fit is fit and res.passive


def test_bad_input_is_named():
    with pytest.raises(ModelError, match="expected a RadiationFit"):
        perturb_residues(radiation_model(two_dof_fit(P1, P1, Q)))
    with pytest.raises(ModelError, match="on_failure"):
        perturb_residues(two_dof_fit(P1, P1, Q), on_failure="ignore")


def _read_quiet(path, **kw):
    import warnings

    from cummins import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # reciprocity / negative-damping warnings of the readers
        return read_hydro(path, **kw)


VESSELS = {
    "semisub": ("mss/semisub/semisub.1", {}),
    "barge": ("capytaine/barge_6dof_deep.nc", {}),
    # fpso.out carries no rho/g/ULEN (MSS README: 1025 kg/m^3, 9.81 m/s^2, ULEN = 1 m)
    "fpso": ("mss/fpso/fpso.1", {"rho": 1025.0, "g": 9.81, "ulen": 1.0}),
    "twocyl": ("capytaine/two_cylinders_deep.nc", {}),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["semisub", "barge", "fpso", "twocyl", "iea"])
def test_vessel_mimo_step(name, data_dir):
    import warnings

    from cummins.identify import fit_radiation
    from cummins.identify.mimo_step import apply_mimo_passivity

    if name == "iea":
        if not IEA.exists():
            pytest.skip(f"{IEA} not available")
        hydro = _read_quiet(IEA)
    else:
        rel, kw = VESSELS[name]
        hydro = _read_quiet(data_dir / rel, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_radiation(hydro, passivity="diagonal")  # the per-coupling fit
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        new = apply_mimo_passivity(fit, hydro)
    if name == "fpso":
        # B(ω) of the FPSO is not positive semidefinite (irregular frequencies, 6.8 %
        # reciprocity error): said, and the nearest passive data are the target
        assert any("data are not passive" in str(w.message) for w in said)
    m0, m1 = radiation_model(fit), radiation_model(new)
    rep = check_passivity(m1)
    ratios = {k: cf.metrics["relerrK"] / fit[k].metrics["relerrK"]
              for k, cf in new.couplings.items()}
    print(f"\n{name}: {new.options['mimo_method']}, states {m0.n_states} -> {m1.n_states}, "
          f"worst relerrK x{max(ratios.values()):.3f}")
    assert rep.passive
    # issue 16: states grow by at most 10 %, no coupling's relerrK by more than 10 %
    assert m1.n_states <= 1.10 * m0.n_states
    over = {f"{k[0]},{k[1]}": round(r, 4) for k, r in ratios.items() if r > 1.10}
    assert not over, over
    # the dense scan agrees with the exact verdict: data frequencies, every pole's resonance
    # and a log grid far beyond the data
    w = [np.geomspace(1e-4, 1e3, 4000)]
    for cf in new.couplings.values():
        p = cf.poles
        w += [cf.omega, np.abs(p.imag[p.imag > 0])]
    w = np.unique(np.concatenate(w))
    assert scaled_min_eig(m1, w[w > 0]).min() > -SCAN_FLOOR
    _check_structure(new, fit)
    # the num/den the per-coupling tools read describe the same couplings: measured up to
    # 3.4e-6 of the peak (FPSO heave, order 29); 1e-4 keeps headroom and is far below any
    # relerrK (>= 1e-3 on these data)
    for cf in new.couplings.values():
        if cf.info.get("mimo_shared_states"):
            wd = np.geomspace(cf.band[0] / 10, cf.band[1] * 10, 400)
            h = cf.frequency_response(wd)
            tf = np.polyval(cf.num, 1j * wd) / np.polyval(cf.den, 1j * wd)
            assert np.abs(tf - h).max() < 1e-4 * np.abs(h).max(), cf.key
            assert siso_passivity(cf.num, cf.den).passive, cf.key


# --------------------------------------------------------------------------------------------
# the pieces that make it fast: each must give what the plain computation gives
# --------------------------------------------------------------------------------------------


def _random_programme(seed):
    """A least-change programme with the structure of _change_cost: column blocks (one per
    'coupling', overlapping), one equality row, and random half-space cuts around x0."""
    rng = np.random.default_rng(seed)
    nvar = 24
    blocks = []
    for cols in (np.arange(0, 10), np.arange(6, 18), np.arange(14, 24), np.arange(0, 24, 3)):
        blocks.append((cols, rng.normal(size=(40, cols.size)), rng.normal(size=40)))
    eq = rng.normal(size=(1, nvar))
    eq /= np.linalg.norm(eq)
    x0 = rng.normal(size=nvar)
    x0 -= eq[0] * (eq[0] @ x0)  # feasible for the equality
    # cuts that a point x* (on the equality) satisfies, most of them tightly: feasible, and
    # x0 violates about half of them
    d = rng.normal(size=nvar)
    xs = x0 + d - eq[0] * (eq[0] @ d)
    rows = [rng.normal(size=nvar) for _ in range(60)]
    rhs = [float(r @ xs) - rng.uniform(0.0, 0.2) for r in rows]
    return blocks, nvar, eq, x0, rows, rhs


@pytest.mark.parametrize("seed", range(5))
def test_min_change_matches_the_dense_programme(seed):
    """Blockwise QR + working set against the plain computation of the same programme: the
    dense cost (one QR of all its rows), the equality eliminated by its null space and every
    cut in one least-distance programme (Lawson & Hanson ch. 23). Known truth: a strictly
    convex QP has one optimum."""
    import scipy.linalg

    from cummins.identify.enforce_siso import least_distance
    from cummins.identify.perturb import _MinChange

    blocks, nvar, eq, x0, rows, rhs = _random_programme(seed)
    M = np.zeros((sum(b[1].shape[0] for b in blocks), nvar))
    t = np.concatenate([b[2] for b in blocks])
    at = 0
    for cols, Mb, _ in blocks:
        M[at: at + Mb.shape[0], cols] = Mb
        at += Mb.shape[0]
    solver = _MinChange(blocks, nvar, eq, x0)
    # constraints arrive in three rounds (as cuts do), so the later solves use the working set
    for k in (20, 40, 60):
        x = solver.solve(rows[:k], rhs[:k])
    G, h = np.array(rows), np.array(rhs)
    assert np.sum(G @ x0 - h < 0) >= 10  # the cuts matter
    # the plain computation: x = x0 + D (dp + N y), min ||[M D; 1e-6 I] δ − [t − M x0; 0]||
    d = 1.0 / np.linalg.norm(M, axis=0)
    Ms = np.vstack([M * d, 1e-6 * np.eye(nvar)])
    r = np.concatenate([t - M @ x0, np.zeros(nvar)])
    N = scipy.linalg.null_space(eq * d)
    dp = np.linalg.lstsq(eq * d, -eq @ x0, rcond=None)[0]
    Q, R = np.linalg.qr(Ms @ N)
    # min ||R y − Qᵀ(r − Ms dp)|| s.t. G D (dp + N y) ≥ h − G x0: z = R y − b, LDP in z
    bvec = Q.T @ (r - Ms @ dp)
    GN = (G * d) @ N
    E = scipy.linalg.solve_triangular(R, GN.T, trans="T").T
    f = h - G @ x0 - (G * d) @ dp - E @ bvec
    z = least_distance(E, f)
    ref = x0 + d * (dp + N @ scipy.linalg.solve_triangular(R, z + bvec))
    assert np.all(G @ ref - h >= -1e-9 * np.abs(h).max())
    assert np.linalg.norm(x - ref) <= 1e-8 * np.linalg.norm(ref)
    assert abs(float((eq @ x)[0])) <= 1e-10 * np.linalg.norm(x)


# --------------------------------------------------------------------------------------------
# a real file nobody tuned to: HAMS DeepCwind, three wave periods
# --------------------------------------------------------------------------------------------


def _deepcwind_per_coupling(data_dir):
    import warnings

    from cummins.identify import fit_radiation

    hydro = _read_quiet(data_dir / "hams_deepcwind" / "Buoy.1", rho=1025.0, g=9.81, ulen=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "only 3 wave frequencies", A∞ poorly determined
        fit = fit_radiation(hydro, passivity="diagonal", workers=1)
    return hydro, fit


def _dense_floor(model, fit):
    w = [np.geomspace(1e-2, 1e4, 4000)]
    for cf in fit.couplings.values():
        p = cf.poles
        # every pole's resonance and ±3 half-widths around it, finely (the bands this data
        # set gave were 0.03 rad/s wide at 39 and 48 rad/s)
        for q in p[p.imag > 0]:
            w.append(q.imag + abs(q.real) * np.linspace(-3.0, 3.0, 601))
    w = np.unique(np.concatenate(w))
    return scaled_min_eig(model, w[w > 0]).min()


def test_perturbation_judges_each_round_on_the_models_own_scale(data_dir):
    # Surge is fitted near zero from three periods (relerrK 100 %): the DOF scale of the
    # start is far from that of the perturbed model, whose scaled peak grew to 9e4, and a
    # round's exact test on the start's scale let a band of -1.6e-6 of the model's own scale
    # pass as roundoff (1e-10 of that peak). check_passivity, on the model's own scale, then
    # refused the result, and the whole fit stopped with an internal error.
    from cummins.identify.perturb import perturb_groups, perturbation_data
    from cummins.validate.passivity import violated_groups

    hydro, fit = _deepcwind_per_coupling(data_dir)
    data = perturbation_data(fit, hydro)[0]
    groups = violated_groups(fit)
    assert [g for g, _ in groups] == [("Surge", "Pitch"), ("Sway", "Roll")]
    for g, bands in groups:
        new, failed, _ = perturb_groups(fit, data, [(g, bands)], reference=fit, quick=True,
                                        margin=1e-6)
        assert not failed
        mine = {k: cf for k, cf in {**fit.couplings, **new}.items()
                if k[0] in g and k[1] in g}
        sub = RadiationFit(couplings=mine, dofs=fit.dofs, added_mass_inf=fit.added_mass_inf,
                           symmetric=fit.symmetric)
        m = radiation_model(sub)
        assert check_passivity(m).passive
        assert _dense_floor(m, sub) > -SCAN_FLOOR


def test_three_period_file_gets_a_passive_model(data_dir):
    import warnings

    from cummins.identify import fit_radiation

    hydro = _read_quiet(data_dir / "hams_deepcwind" / "Buoy.1", rho=1025.0, g=9.81, ulen=1.0)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        fit = fit_radiation(hydro, workers=1)
    assert any("only 3 wave frequencies" in str(w.message) for w in said)
    m = radiation_model(fit)
    assert fit.all_passive and check_passivity(m).passive
    assert _dense_floor(m, fit) > -SCAN_FLOOR
    assert set(fit.options["mimo_method"].values()) <= {"residue perturbation",
                                                         "common poles, residue perturbation",
                                                         "thorough"}


@pytest.mark.slow  # the thorough enforcement: 10 s (65 s with scipy 1.13's NNLS)
def test_a_group_the_reassembly_check_refuses_goes_to_the_next_method(data_dir, monkeypatch):
    # If the perturbation's certificate and the re-assembled model's exact test ever disagree
    # again, that group is handed to the next method; the body is not lost to it.
    import cummins.validate.passivity as vp
    from cummins.identify.mimo_step import apply_mimo_passivity

    hydro, fit = _deepcwind_per_coupling(data_dir)
    real = vp.check_passivity
    refused: list[tuple[str, ...]] = []

    def once_refusing(model, **kw):
        # the first re-assembly check (a RadiationFit of one group's couplings) says no
        rep = real(model, **kw)
        if not refused and isinstance(model, RadiationFit):
            refused.append(tuple(sorted({d for k in model.couplings for d in k})))
            return type(rep)(**{**rep.__dict__, "passive": False})
        return rep

    monkeypatch.setattr(vp, "check_passivity", once_refusing)
    new = apply_mimo_passivity(fit, hydro, workers=1)
    monkeypatch.setattr(vp, "check_passivity", real)
    assert refused
    methods = new.options["mimo_method"]
    # the refused group moved on (three periods cannot determine a common-pole refit, which
    # says so: the thorough enforcement took it)
    assert methods["Surge,Pitch"] == "thorough"
    assert methods["Sway,Roll"] == "residue perturbation"
    assert check_passivity(radiation_model(new)).passive
