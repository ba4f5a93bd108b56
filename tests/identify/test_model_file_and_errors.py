"""Model file round trip (exact) and bad-input errors."""

from __future__ import annotations

import numpy as np
import pytest

import cummins
from cummins import FitError, HydroDataError, fit_radiation, read_model, write_model
from cummins.hydro import build_hydro
from cummins.identify.core import fit_rational

from ._truth import dataset, truth


@pytest.fixture(scope="module")
def small_fit(data_dir):
    ds = cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")
    return fit_radiation(ds, passivity="diagonal",
                         couplings=[("Heave", "Heave"), ("Surge", "Pitch")], refine=False)


def test_model_file_round_trip_exact(small_fit, tmp_path):
    path = write_model(small_fit, tmp_path / "m.nc")
    back = read_model(path)
    assert back.dofs == small_fit.dofs and back.ainf_mode == small_fit.ainf_mode
    assert back.symmetric == small_fit.symmetric and back.version == small_fit.version
    assert back.options == small_fit.options and back.source == small_fit.source
    assert len(back.source["sha256"]) == 64
    np.testing.assert_array_equal(back.added_mass_inf, small_fit.added_mass_inf)
    assert list(back.couplings) == list(small_fit.couplings)
    for key, c in small_fit.couplings.items():
        b = back.couplings[key]
        for name in ("num", "den", "A", "B", "C", "D", "omega"):
            np.testing.assert_array_equal(getattr(b, name), getattr(c, name))
        for name in ("influenced_dof", "radiating_dof", "order", "stable", "passive", "band",
                     "dropped", "added_mass_inf", "ainf_estimated"):
            assert getattr(b, name) == getattr(c, name), name
        assert dict(b.metrics) == dict(c.metrics)
        assert dict(b.order_selection) == dict(c.order_selection)
        assert dict(b.info) == dict(c.info)


def test_model_file_refuses_overwrite(small_fit, tmp_path):
    path = write_model(small_fit, tmp_path / "m.nc")
    with pytest.raises(FileExistsError):
        write_model(small_fit, path)
    write_model(small_fit, path, overwrite=True)


def test_no_ainf_with_data_mode_asks_for_joint_identification():
    num, den = truth(4)
    w = np.linspace(0.05, 4.0, 40)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    ds = build_hydro(w, (2e5 + K.imag / w)[:, None, None], K.real[:, None, None], ["Heave"])
    with pytest.raises(
        HydroDataError,
        match=r"no infinite-frequency added mass.*ainf='estimate'.*joint identification",
    ):
        fit_radiation(ds, passivity="diagonal", ainf="data")


def test_zero_coupling_is_skipped():
    num, den = truth(4)
    w = np.linspace(0.05, 4.0, 40)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    A = np.zeros((w.size, 2, 2))
    B = np.zeros((w.size, 2, 2))
    A[:, 0, 0] = A[:, 1, 1] = 2e5 + K.imag / w
    B[:, 0, 0] = B[:, 1, 1] = K.real
    ds = build_hydro(w, A, B, ["Surge", "Heave"], added_mass_inf=np.diag([2e5, 2e5]))
    fit = fit_radiation(ds, passivity="diagonal", refine=False)
    assert set(fit.couplings) == {("Surge", "Surge"), ("Heave", "Heave")}
    fit2 = fit_radiation(ds, passivity="diagonal",
                         couplings=[("Surge", "Heave"), ("Heave", "Heave")], refine=False)
    assert set(fit2.couplings) == {("Heave", "Heave")}


def test_order_above_data_support_is_a_clear_error():
    num, den = truth(4)
    w = np.linspace(0.05, 4.0, 10)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    with pytest.raises(FitError, match=r"order 11 needs 21 real parameters but 10 frequencies"):
        fit_rational(w, K, 11)
    ds, _ = dataset(num, den, w)
    with pytest.raises(FitError, match="lower the order"):
        fit_radiation(ds, passivity="diagonal", order=12)
    with pytest.raises(FitError, match="integer >= 2"):
        fit_rational(w, K, 1)
