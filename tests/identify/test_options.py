"""Options of fit_radiation on known truth (order, band, wild points, weights, passivity), and
FitOptions: the defaults of every fit function, the checks, options= against keywords."""

from __future__ import annotations

import dataclasses
import inspect
import re

import numpy as np
import pytest

from cummins import FitError, FitOptions, fit_coupling, fit_coupling_joint, fit_radiation
from cummins.identify.options import JOINT_MAX_ITER, enforces_diagonal
from cummins.identify.order import judge_order, select_order
from cummins.identify.prepare import residual_outliers
from cummins.identify.radiation import requirements_shortfalls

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


# ----------------------------------------------------------------------------- FitOptions


def _defaults(func):
    return {n: p.default for n, p in inspect.signature(func).parameters.items()
            if p.default is not inspect.Parameter.empty}


FIELDS = [f.name for f in dataclasses.fields(FitOptions)]
#: The defaults that legitimately differ by function (FitOptions' docstring says why):
#: one coupling has no MIMO step, and fit_coupling_joint on its own keeps its 30 SK iterations.
DIFFER = {
    (fit_coupling, "passivity"): "diagonal",
    (fit_coupling_joint, "passivity"): "diagonal",
    (fit_coupling_joint, "max_iter"): JOINT_MAX_ITER,
    (requirements_shortfalls, "passivity"): "diagonal",
}


@pytest.mark.parametrize("func", [fit_radiation, fit_coupling, fit_coupling_joint,
                                  select_order, judge_order, requirements_shortfalls])
def test_defaults_are_those_of_the_functions(func):
    # read off the signatures, so that a default changed in one place only fails here
    d = _defaults(func)
    shared = [f for f in FIELDS if f in d]
    assert shared, func.__name__
    want = {f: DIFFER.get((func, f), getattr(FitOptions(), f)) for f in shared}
    assert {f: d[f] for f in shared} == want


@pytest.mark.parametrize("func", [fit_radiation, fit_coupling, fit_coupling_joint])
def test_every_option_of_a_fit_function_is_a_field(func):
    # a keyword added to a fit function without FitOptions (or the reverse) fails here
    calls = {"couplings", "workers", "options"}  # the call's own arguments, not the model's
    kw = {n for n, p in inspect.signature(func).parameters.items() if p.kind is p.KEYWORD_ONLY}
    assert "options" in kw and kw - calls <= set(FIELDS)
    if func is fit_radiation:
        # only the A∞-sensitivity options are reached through options= alone
        assert set(FIELDS) - kw == {"spread_tolerance", "band_cuts"}


def test_passivity_has_one_rule():
    got = {p: (FitOptions(passivity=p).enforce_diagonal, FitOptions(passivity=p).mimo,
               FitOptions(passivity=p).check_only) for p in ("diagonal", "mimo", "check")}
    assert got == {"diagonal": (True, False, False), "mimo": (True, True, False),
                   "check": (False, False, True)}
    assert all(enforces_diagonal(p) == FitOptions(passivity=p).enforce_diagonal
               for p in ("diagonal", "mimo", "check"))


def test_frozen():
    opts = FitOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.tolerance = 0.1  # type: ignore[misc]
    assert dataclasses.replace(opts, tolerance=0.1).tolerance == 0.1 and opts.tolerance == 0.01


@pytest.mark.parametrize("field, value, message", [
    ("passivity", "foo", "passivity must be one of ('diagonal', 'check', 'mimo'), got 'foo'"),
    ("ainf", "x", "ainf must be one of ('auto', 'data', 'estimate'), got 'x'"),
    ("tolerance", -1, "tolerance must be a number >= 0"),
    ("tolerance", float("nan"), "tolerance must be a number >= 0"),
    ("tolerance", "0.01", "tolerance must be a number >= 0"),
    ("r2_min", 1.5, "r2_min must be a number <= 1"),
    ("max_order", 1, "max_order must be >= 2, got 1"),
    ("max_order", 12.5, "max_order must be an integer >= 2"),
    ("max_iter", -3, "max_iter must be >= 0, got -3"),
    ("max_iter", True, "max_iter must be an integer >= 0"),
    ("negligible", -0.1, "negligible must be a number >= 0"),
    ("symmetric", "yes", "symmetric must be True or False or None"),
    ("refine", "no", "refine must be True or False, got 'no'"),
    ("order", "best", "order must be 'auto', an int or a dict of ints per coupling"),
    ("order", 1, "order must be an integer >= 2"),
    ("order", {("Heave", "Heave"): 0}, "order must be an integer >= 2"),
    ("order", {"Heave,Heave": 6}, "order: the keys of a per-coupling dict are (influenced, "
                                  "radiating) pairs"),
    ("band", (3.0, 1.0), "omega_min must be below omega_max"),
    ("band", (1.0,), "band must be (omega_min, omega_max)"),
    ("wild_points", "bogus", "wild_points must be 'auto', 'none' or a list of frequencies"),
    ("wild_points", 1.5, "wild_points must be a list of frequencies"),
    ("keep_points", ["x"], "keep_points must be a list of frequencies"),
    ("weights", "heavy", "weights must be None, 'uniform', 'paper', a callable or a dict"),
    ("weights", 3.0, "weights must be None, 'uniform', 'paper', a callable of omega"),
    ("spread_tolerance", 0, "spread_tolerance must be a number > 0"),
    ("band_cuts", (0.1, 1.5), "band_cuts must be fractions between 0 and 1"),
])
def test_a_bad_value_is_a_fit_error_naming_it(field, value, message, ds6):
    with pytest.raises(FitError) as exc:
        FitOptions(**{field: value})
    assert message in str(exc.value) and field in str(exc.value)
    # the fit functions check their keywords with the same rule and message, before any work
    with pytest.raises(FitError, match=re.escape(message)):
        fit_radiation(ds6, **{field: value}) if field not in ("spread_tolerance",
                                                              "band_cuts") else \
            fit_coupling_joint(ds6, "Heave", "Heave", **{field: value})


def test_good_values_pass():
    # per-coupling dicts, numpy scalars, callables, arrays of frequencies: as the fit takes them
    FitOptions(order={("Heave", "Heave"): 6, ("Surge", "Surge"): "auto"}, band=(0.1, 3.0),
               tolerance=np.float64(0.02), max_order=np.int64(12), weights=lambda w: w,
               wild_points={("Heave", "Heave"): [0.5, 0.6], ("Surge", "Surge"): "none"},
               keep_points=np.array([0.5]), symmetric=np.bool_(True), max_iter=0,
               negligible=0, band_cuts=[0.2])


@pytest.fixture(scope="module")
def semisub():
    import cummins

    return cummins.read_hydro(cummins.examples.path("semisub"))


def _same_fit(a, b):
    return (np.array_equal(a.num, b.num) and np.array_equal(a.den, b.den)
            and a.added_mass_inf == b.added_mass_inf and a.dropped == b.dropped
            and a.metrics == b.metrics and a.passive == b.passive)


def test_a_fit_through_options_is_the_fit_through_keywords(semisub):
    # bit for bit: the same numbers reach the same code
    key = ("Heave", "Heave")
    kw = dict(order=6, passivity="diagonal", tolerance=0.02, weights="paper")
    a = fit_coupling(semisub, *key, **kw)
    b = fit_coupling(semisub, *key, options=FitOptions(**kw))
    assert _same_fit(a, b) and a.order == 6
    ra = fit_radiation(semisub, couplings=[key], workers=1, **kw)
    rb = fit_radiation(semisub, couplings=[key], workers=1, options=FitOptions(**kw))
    assert _same_fit(ra.couplings[key], rb.couplings[key]) and ra.options == rb.options
    # a keyword equal to the options' value is no conflict
    c = fit_coupling(semisub, *key, order=6, options=FitOptions(**kw))
    assert _same_fit(a, c)


def test_the_joint_fit_through_options(semisub):
    key = ("Heave", "Heave")
    # on its own the joint fit keeps its 30 SK iterations; options carry them explicitly
    a = fit_coupling_joint(semisub, *key, order=6)
    b = fit_coupling_joint(semisub, *key, options=FitOptions(order=6, passivity="diagonal",
                                                            max_iter=JOINT_MAX_ITER))
    assert _same_fit(a, b) and a.ainf_estimated
    # through fit_coupling (and fit_radiation) it takes options.max_iter, 20 by default
    c = fit_coupling(semisub, *key, order=6, ainf="estimate")
    d = fit_coupling_joint(semisub, *key, options=FitOptions(order=6, ainf="estimate"))
    assert _same_fit(c, d)


def test_a_keyword_beside_conflicting_options_is_an_error(semisub):
    with pytest.raises(FitError, match=r"order=4 \(options.order=6\) given both as keyword and "
                                       "in options"):
        fit_coupling(semisub, "Heave", "Heave", order=4, options=FitOptions(order=6))
    with pytest.raises(FitError, match="max_iter=12"):
        fit_coupling_joint(semisub, "Heave", "Heave", max_iter=12, options=FitOptions())
    with pytest.raises(FitError, match="options must be a cummins.FitOptions, got dict"):
        fit_radiation(semisub, options={"order": 6})


@pytest.mark.parametrize("passivity, enforced", [("mimo", True), ("diagonal", True),
                                                  ("check", False)])
def test_one_coupling_follows_the_one_passivity_rule(passivity, enforced, semisub, monkeypatch):
    # what fit_coupling asks of the final model's passivity: the rule of FitOptions for every
    # mode (before it, fit_coupling called alone with "mimo" asked for no enforcement, while
    # its order search and fit_coupling_joint did; on the bundled data the order search's
    # passive candidates made the two agree, so the request itself is what is pinned here)
    import cummins.identify.radiation as radiation

    asked = []
    real = radiation.make_coupling_fit

    def spy(*args, **kw):
        asked.append(kw["enforce_passivity"])
        return real(*args, **kw)

    monkeypatch.setattr(radiation, "make_coupling_fit", spy)
    c = fit_coupling(semisub, "Heave", "Heave", order=6, passivity=passivity)
    assert asked == [enforced] and c.passive is True


def test_split_and_the_run_config():
    from cummins.config import fit_run_from_config
    from cummins.errors import FileFormatError

    opts, rest = FitOptions.split({"order": 6, "workers": 1, "couplings": [("Heave", "Heave")]})
    assert opts == FitOptions(order=6) and rest == {"workers": 1,
                                                   "couplings": [("Heave", "Heave")]}
    cfg = {"fit": {"max_order": 12, "band": [0.1, 2.0], "workers": 1,
                   "order": {"Heave,Heave": 6}}}
    opts, rest = fit_run_from_config(cfg, path="run.toml")
    assert opts == FitOptions(max_order=12, band=(0.1, 2.0), order={("Heave", "Heave"): 6})
    assert rest == {"workers": 1}
    with pytest.raises(FileFormatError, match=r"run.toml.*\[fit\]: tolerance must be a number"):
        fit_run_from_config({"fit": {"tolerance": -1}}, path="run.toml")
    with pytest.raises(FileFormatError, match=r"unknown option\(s\) \['colour'\]"):
        fit_run_from_config({"fit": {"colour": "blue"}}, path="run.toml")


def test_the_docstring_example_runs():
    import doctest

    import cummins.identify.options as mod

    test = doctest.DocTestFinder(recurse=False).find(mod.FitOptions, "FitOptions", globs={})[0]
    out: list[str] = []
    res = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS).run(test, out=out.append)
    assert res.attempted >= 3 and res.failed == 0, "".join(out)
