"""Options of fit_radiation on known truth: order, band, wild points, weights, passivity."""

from __future__ import annotations

import numpy as np
import pytest

from cummins import FitError, fit_radiation
from cummins.identify.prepare import residual_outliers

from ._truth import dataset, truth

W = np.linspace(0.05, 4.0, 60)


@pytest.fixture(scope="module")
def ds6():
    num, den = truth(6)
    return dataset(num, den, W)[0]


def test_order_int_and_dict(ds6):
    key = ("Heave", "Heave")
    assert fit_radiation(ds6, passivity="diagonal", order=8).couplings[key].order == 8
    fit = fit_radiation(ds6, passivity="diagonal", order={key: 4})
    c = fit.couplings[key]
    assert c.order == 4 and c.info["order_rule"] == "given" and c.order_selection == {}


def test_band_and_explicit_wild_points(ds6):
    key = ("Heave", "Heave")
    wild = [float(W[20]), float(W[40])]
    c = fit_radiation(ds6, passivity="diagonal", band=(0.2, 3.0), wild_points=wild).couplings[key]
    assert c.omega.min() >= 0.2 and c.omega.max() <= 3.0
    inside = W[(W >= 0.2) & (W <= 3.0)]
    assert c.band == (inside[0], inside[-1])  # the band asked for, clipped to the data
    assert [w for w, _ in c.dropped] == wild
    assert all(r == "given by the user" for _, r in c.dropped)
    c2 = fit_radiation(ds6, passivity="diagonal", band={key: (0.5, 2.0)}).couplings[key]
    assert c2.omega.min() >= 0.5 and c2.omega.max() <= 2.0
    with pytest.raises(FitError, match="not a frequency of the data"):
        fit_radiation(ds6, passivity="diagonal", wild_points=[1.01234])
    with pytest.raises(FitError, match="no data frequency lies in the band"):
        fit_radiation(ds6, passivity="diagonal", band=(10.0, 20.0))


def test_wild_point_found_and_reported():
    num, den = truth(6)
    ds = dataset(num, den, W)[0]
    B = ds["radiation_damping"].values.copy()
    B[30, 0, 0] *= 1.3  # one wild point, +30 % in damping
    ds["radiation_damping"] = ds["radiation_damping"].copy(data=B)
    c = fit_radiation(ds, passivity="diagonal").couplings[("Heave", "Heave")]
    assert [round(w, 6) for w, _ in c.dropped] == [round(W[30], 6)]
    assert "wild point" in c.dropped[0][1]
    assert c.order == 6 and c.metrics["relerrK"] < 1e-6  # the rest is the truth again
    c_none = fit_radiation(ds, passivity="diagonal",
                           wild_points="none").couplings[("Heave", "Heave")]
    assert c_none.dropped == () and c_none.metrics["relerrK"] > 1e-3


def test_residual_outliers_keeps_runs():
    K = np.ones(50, complex)
    Kh = K.copy()
    Kh[10] += 0.5
    Kh[20:23] += 0.5  # a run: the model's fault, not three wild points
    assert list(residual_outliers(K, Kh)) == [10]


def test_weights_and_passivity_check(ds6):
    key = ("Heave", "Heave")
    c = fit_radiation(ds6, passivity="diagonal", weights="paper").couplings[key]
    assert c.order == 6 and c.metrics["relerrK"] < 1e-8
    c = fit_radiation(ds6, passivity="diagonal", weights=lambda w: 1.0 + w).couplings[key]
    assert c.order == 6
    c = fit_radiation(ds6, passivity="check").couplings[key]
    assert c.passive is True
    with pytest.raises(FitError, match="weights must be"):
        fit_radiation(ds6, passivity="diagonal", weights="heavy")
    with pytest.raises(FitError, match="passivity must be one of"):
        fit_radiation(ds6, passivity="always")
    with pytest.raises(FitError, match="order must be 'auto'"):
        fit_radiation(ds6, passivity="diagonal", order="best")
