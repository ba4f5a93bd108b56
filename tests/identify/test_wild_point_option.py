"""wild_points option: which couplings run the model-based wild-point search after the fit."""

from __future__ import annotations

import numpy as np

from cummins.identify.prepare import wild_point_option

HH = ("Heave", "Heave")
PP = ("Pitch", "Pitch")


def test_global_modes():
    assert wild_point_option("auto", HH) == ("auto", True)
    assert wild_point_option("none", HH) == ("none", False)


def test_per_coupling_mode_none_turns_the_search_off_for_that_coupling_only():
    opt = {HH: "none"}
    assert wild_point_option(opt, HH) == ("none", False)
    assert wild_point_option(opt, PP) == ("auto", True)  # not named: default "auto"


def test_explicit_points_never_search():
    wp, search = wild_point_option([0.5, 1.0], HH)
    assert wp == [0.5, 1.0] and search is False
    wp, search = wild_point_option(np.array([0.5, 1.0]), HH)  # an array is a list of points
    assert search is False
