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
    fit = fit_radiation(ds, max_order=6)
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


def test_requirements_met_agrees_with_the_metrics(data_dir):
    ds = _capytaine(data_dir / "capytaine" / "cylinder_finite_depth.nc")
    fit = fit_radiation(ds)
    for key, c in fit.couplings.items():
        err = c.metrics["relerrK"]
        why = c.info["requirements_not_met"]
        assert c.info["requirements_met"] is (not why), key
        assert (err > 0.01) == any(r.startswith("relerrK") for r in why), (key, err, why)
        # "not causal" is only said of a coupling that missed its tolerance (issue 17: heave
        # of a held-out hull was called not causal although it met the tolerance)
        if (c.info.get("causality") or {}).get("consistent") is False:
            assert err > 0.01, key
