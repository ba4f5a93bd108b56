"""The shortcuts of the order search (issue 18) give what the long way gives.

- the compact rule: the default order is the lowest judged order that meets every requirement,
  every order below it was judged and missed one;
- a diagonal made passive by the dense-grid programme is certified by the exact test and costs
  no more relerrK than the exact enforcement from the same unconstrained fit;
- screening only the candidates that can rank among the best (:func:`_screen_lowest`) picks
  the same ones as screening all of them;
- the memoised irregular-frequency search answers for the data it is given, not for older data;
- a remembered model response is that of the model as it was given, and a peak ratio computed
  only when read is the one computed at once.
"""

from __future__ import annotations

import numpy as np
import pytest

import cummins
from cummins import fit_radiation
from cummins.identify.core import enforce_passive_numerator, refit_numerator
from cummins.identify.order import _screen_lowest
from cummins.identify.prepare import prepare_coupling
from cummins.lti import evaluate
from cummins.validate.passivity import siso_passivity


@pytest.fixture(scope="module")
def semisub(data_dir):
    return cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")


@pytest.fixture(scope="module")
def semisub_fit(semisub):
    return fit_radiation(semisub, passivity="diagonal", workers=1)


def test_default_order_is_the_lowest_that_meets_the_requirements(semisub_fit):
    for key, c in semisub_fit.couplings.items():
        assert c.info["order_rule"] == "lowest accepted order", key
        curve = c.order_selection
        # every order from 2 up to the chosen one was judged, in turn, and only the last passed
        assert curve["order"] == list(range(2, c.order + 1)), key
        assert curve["accepted"][-1] and not any(curve["accepted"][:-1]), key
        assert c.metrics["relerrK"] <= 0.01 and c.info["requirements_met"], key


def test_grid_passive_numerator_is_certified_and_as_good_as_exact_enforcement(semisub_fit, semisub):
    names = [str(d) for d in semisub["influenced_dof"].values]
    via_grid = [c for c in semisub_fit.couplings.values()
                if (c.info.get("passivity_enforcement") or {}).get("method", "").startswith(
                    "dense-grid")]
    assert via_grid  # the semisub's surge, sway, roll, pitch and yaw go this way
    for c in via_grid:
        # an independent exact test of the model that was returned
        assert c.passive and siso_passivity(c.num, c.den).passive, c.key
        # the exact enforcement (poles kept) from the same unconstrained fit of the same order
        k = names.index(c.influenced_dof)
        prep = prepare_coupling(semisub, c.influenced_dof, c.radiating_dof,
                                added_mass_inf=float(semisub["added_mass_inf"].values[k, k]))
        np.testing.assert_array_equal(prep.omega, c.omega)
        raw = refit_numerator(c.omega, prep.K, c.den)  # the residue least squares, poles kept
        exact_num, info = enforce_passive_numerator(c.omega, prep.K, raw, c.den)
        assert info["passive_after"]
        exact = (np.linalg.norm(prep.K - evaluate(exact_num, c.den, c.omega))
                 / np.linalg.norm(prep.K))
        # both minimise the same misfit over the residues under Re K̂ >= 0, the grid version at
        # 430 points at once, the exact one where the exact test finds violations: the models
        # differ between the grid points only (measured: relerrK equal to 6-7 digits); 1e-3 is
        # the "3-4 digits" the screen is trusted to when it ranks orders (order.SCREEN_SLACK)
        assert abs(c.metrics["relerrK"] - exact) <= 1e-3 * exact, c.key


def _candidates(raw):
    return [{"n": i + 2, "raw": r, "err": r, "certified": False, "enforced": False}
            for i, r in enumerate(raw)]


def _best_two(group):
    return [(c["n"], c["err"]) for c in sorted(group, key=lambda c: (c["err"], c["n"]))[:2]]


def test_screen_lowest_picks_what_screening_all_picks():
    rng = np.random.default_rng(18)
    for trial in range(200):
        m = int(rng.integers(1, 12))
        raw = rng.uniform(0.005, 0.05, m)
        # the passive relerrK of a candidate: its raw one, or (70 %) more
        passive_err = raw * (1 + rng.exponential(0.5, m) * (rng.uniform(size=m) < 0.7))

        def screen(c, errs=passive_err):
            c["err"] = errs[c["n"] - 2]

        lazy, full = _candidates(raw), _candidates(raw)
        for k in (2, 1):
            _screen_lowest(lazy, k, screen)
        for c in full:
            screen(c)
        assert _best_two(lazy) == _best_two(full), trial


def test_irregular_frequency_memo_follows_the_data(semisub):
    a = prepare_coupling(semisub, "Heave", "Heave",
                         added_mass_inf=float(semisub["added_mass_inf"].values[2, 2]))
    # a spike injected into heave damping at one interior frequency, as an irregular frequency
    # makes it (negative diagonal damping, 30 % of the peak): the same question on changed data
    spoilt = semisub.copy(deep=True)
    B = spoilt["radiation_damping"].values
    m = 14
    B[m, 2, 2] = -0.3 * np.abs(B[:, 2, 2]).max()
    b = prepare_coupling(spoilt, "Heave", "Heave",
                         added_mass_inf=float(semisub["added_mass_inf"].values[2, 2]))
    w = float(semisub["omega"].values[m])
    assert w not in [x for x, _ in a.dropped]
    assert w in [x for x, _ in b.dropped]
    # and the original data still get their own answer
    c = prepare_coupling(semisub, "Heave", "Heave",
                         added_mass_inf=float(semisub["added_mass_inf"].values[2, 2]))
    assert c.dropped == a.dropped


def test_remembered_model_response_is_the_model_given_then():
    """lti.model_response keeps copies: a caller that changes its num or den in place after an
    evaluation gets the new model's response, and the old values still give the old one."""
    w = np.geomspace(0.05, 5.0, 40)
    # a double pole: the polynomial form, which reads num and den when it is called
    den = np.poly([-0.3, -0.3, -2.0])
    num = np.array([1.0, 0.4, 0.0])
    s = 1j * w
    first = evaluate(num, den, w)
    # (the same formula as the polynomial form: equal to rounding of one evaluation)
    np.testing.assert_allclose(first, np.polyval(num, s) / np.polyval(den, s), rtol=1e-12)
    kept = num.copy()
    num[0] = 3.0
    np.testing.assert_allclose(evaluate(num, den, w), np.polyval(num, s) / np.polyval(den, s),
                               rtol=1e-12)
    np.testing.assert_array_equal(evaluate(kept, den, w), first)


def test_lazy_peak_ratio_is_the_eager_one(semisub):
    """A candidate that its cheap criteria reject gets its peak ratio when it is read
    (order._Candidate), and that value is core.peak_ratio of its model."""
    from cummins.identify.core import peak_ratio
    from cummins.identify.order import _Judge

    names = [str(d) for d in semisub["influenced_dof"].values]
    k = names.index("Heave")
    ainf = float(semisub["added_mass_inf"].values[k, k])
    prep = prepare_coupling(semisub, "Heave", "Heave", added_mass_inf=ainf)
    # tolerance 1e-9: no order-4 fit meets it, so the guard is not needed for the verdict
    J = _Judge(prep.omega, prep.K, prep.added_mass, prep.damping, ainf, 4, weights=None,
               max_iter=20, tolerance=1e-9, r2_min=0.99, passive=False, refine=False,
               avoid=None, rise_guard=True)
    c = J.candidate(None, "levy")
    assert not c["accepted"] and "pk" not in c
    assert c["pk"] == peak_ratio(c["num"], c["den"], prep.K)
    assert "pk" in c
