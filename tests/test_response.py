"""Force-to-motion (section 6): parametric (21) from the model against non-parametric (19) from
the data."""

from __future__ import annotations

import numpy as np
import pytest
from timedomain.test_simulate import coupling, read

from cummins import build_hydro
from cummins.errors import HydroDataError, ModelError
from cummins.models import RadiationFit
from cummins.timedomain import cummins_model
from cummins.validate.response import compare_force_to_motion, force_to_motion, force_to_motion_data

DOFS = ("Heave", "Pitch")
PARTS = {
    ("Heave", "Heave"): ([2.0e5, 1.0e5, 0.0], [1.0, 1.3, 0.9, 0.2]),
    ("Heave", "Pitch"): ([-3.0e5, 0.0], [1.0, 0.8, 0.7]),
    ("Pitch", "Pitch"): ([4.0e7, 0.0], [1.0, 0.6, 0.5]),
}


def known_truth():
    """Data generated from a rational K̂: A = A∞ + Im(K̂/ω), B = Re K̂ (52)-(53), and its model."""
    fits = {k: coupling(*k, *v) for k, v in PARTS.items()}
    ainf = np.array([[1.0e6, -2.0e6], [-2.0e6, 5.0e8]])
    fit = RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=ainf)
    w = np.linspace(0.05, 3.0, 60)
    K = np.zeros((w.size, 2, 2), complex)
    for (i, j), cf in fits.items():
        a, b = DOFS.index(i), DOFS.index(j)
        K[:, a, b] = K[:, b, a] = cf.frequency_response(w)
    M = np.array([[2.0e6, 1.0e6], [1.0e6, 1.0e9]])
    G = np.diag([3.0e6, 2.0e9])
    hydro = build_hydro(w, ainf + np.imag(K) / w[:, None, None], np.real(K), list(DOFS),
                        added_mass_inf=ainf, inertia_matrix=M, hydrostatic_stiffness=G)
    return hydro, fit


def test_known_truth_parametric_equals_non_parametric():
    hydro, fit = known_truth()
    model = cummins_model(fit, hydro, extra_damping=np.diag([1e4, 0.0]))
    Hm = force_to_motion(model, hydro.omega.values)
    Hd = force_to_motion_data(hydro, extra_damping=model.extra_damping)
    assert Hm.dims == ("omega", "motion_dof", "force_dof")
    atol = 1e-12 * np.abs(Hd.values).max()
    np.testing.assert_allclose(Hm.values, Hd.values, rtol=1e-9, atol=atol)
    Vm = force_to_motion(model, hydro.omega.values, output="velocity")
    jw = 1j * hydro.omega.values[:, None, None]
    atol = 1e-12 * np.abs(Vm.values).max()
    np.testing.assert_allclose(Vm.values, jw * Hm.values, rtol=1e-9, atol=atol)
    cmp = compare_force_to_motion(model, hydro)
    assert max(v["l2"] for v in cmp.values()) < 1e-9


def test_compare_detects_a_wrong_model():
    hydro, fit = known_truth()
    # 10 % too much heave damping in the model shows up at the heave resonance
    fits = dict(fit.couplings)
    num, den = PARTS[("Heave", "Heave")]
    fits[("Heave", "Heave")] = coupling("Heave", "Heave", 1.1 * np.asarray(num), den)
    wrong_fit = RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=fit.added_mass_inf)
    wrong = cummins_model(wrong_fit, hydro)
    cmp = compare_force_to_motion(wrong, hydro)
    assert cmp["Heave"]["max_abs"] > 0.02


def test_data_response_errors():
    hydro, _ = known_truth()
    with pytest.raises(HydroDataError, match="not data frequencies"):
        force_to_motion_data(hydro, [0.123])
    with pytest.raises(HydroDataError, match="unknown DOFs"):
        force_to_motion_data(hydro, dofs=["Surge"])
    with pytest.raises(ModelError, match="output"):
        force_to_motion_data(hydro, output="acceleration")
    bare = hydro.drop_vars("inertia_matrix")
    with pytest.raises(HydroDataError, match="mass="):
        force_to_motion_data(bare)


@pytest.mark.parametrize(
    ("path", "tolerance"),
    [
        # the semisub's roll and pitch resonances (ω ≈ 0.16 rad/s) sit where B is tiny: there
        # |H| = 1/(ω B̂), so a fit judged at relerrK 1 % (the default) misses (19) by 6 % in
        # pitch; the documented remedy is a tighter fit tolerance (measured: pitch 0.24 % of
        # peak |H|, 1.3 % complex L2 at tolerance=1e-3)
        ("mss/semisub/semisub.1", 1e-3),
        ("capytaine/barge_6dof_deep.nc", None),
    ],
)
def test_six_dof_parametric_matches_non_parametric(data_dir, path, tolerance):
    import cummins

    hydro = read(data_dir / path)
    opts = {} if tolerance is None else {"tolerance": tolerance}
    fit = cummins.fit_radiation(hydro, **opts)
    assert fit.all_stable
    model = cummins_model(fit, hydro)
    cmp = compare_force_to_motion(model, hydro)
    assert len(cmp) == 6
    for dof, m in cmp.items():
        # issue 5: within 2 % over the data band for every diagonal term, both as the error of
        # |H| relative to its peak and as the complex L2 error (measured ≤ 1.3 % semisub,
        # ≤ 1.5 % barge)
        assert m["max_abs"] < 0.02, (dof, m)
        assert m["l2"] < 0.02, (dof, m)
