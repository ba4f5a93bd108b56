"""Every claim `cummins fit` prints agrees with the numbers beside it (issue 19).

The fit table (relerrK, R², stable, passive, "data not causal") and the "do not meet the
requirements" warnings are parsed from the CLI's own output and checked against numbers
recomputed here from the written model file and the data, by brute force where the package
uses exact tests: relerrK and R² from K̂(jω) at the fitted frequencies, stability from the
eigenvalues of A, the peak and passivity on a dense grid of 200 000 points plus ±3 half-widths
around every pole pair, the rise past the band on 4000 points over ω_max … 100 ω_max.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from clirun import run

import cummins
from cummins.identify.order import CAUSALITY_FACTOR, RISE_PAST_BAND

TOL = 0.01  # the default tolerance of `cummins fit`
R2_MIN = 0.99
GUARD = 1.1

ROW = re.compile(
    r"^(?P<key>\S+–\S+)\s+(?P<n>\d+)\s+(?P<R2A>[-\d.]+|–)\s+(?P<R2B>[-\d.]+|–)\s+"
    r"(?P<relerrK>[-\d.]+)%\s+(?P<stable>yes|NO)\s+(?P<passive>yes|NO|n/a)\s+\S+\s+(?:yes|no)"
    r"(?P<rest>.*)$")


def _dense(c):
    p = c.poles
    p = p[p.imag > 0]
    k = np.linspace(-3.0, 3.0, 601)
    w = np.concatenate([np.geomspace(1e-4, 1e3, 200_000),
                        (p.imag[:, None] + k * np.abs(p.real)[:, None]).ravel()])
    w = np.sort(w[w > 0])
    return w, c.frequency_response(w)


def _recomputed(c, hydro, symmetric):
    """The numbers of one coupling, from its model and the data. A symmetric fit (upper
    triangle, reciprocity) was fitted to (X_ij + X_ji)/2 of A, B and A∞ and reports its
    metrics against that: the same average is formed here."""
    def side(var, i, j):
        x = hydro[var].sel(influenced_dof=i, radiating_dof=j)
        return x.sel(omega=c.omega, method="nearest").values if "omega" in x.dims else float(x)

    i, j = c.influenced_dof, c.radiating_dof
    sides = [(i, j), (j, i)] if symmetric else [(i, j)]
    A, B = (np.mean([side(v, *s) for s in sides], axis=0)
            for v in ("added_mass", "radiation_damping"))
    assert np.mean([side("added_mass_inf", *s) for s in sides]) == pytest.approx(
        c.added_mass_inf, rel=1e-12)
    K = B + 1j * c.omega * (A - c.added_mass_inf)
    kh = c.frequency_response(c.omega)
    ah, bh = np.imag(kh / c.omega) + c.added_mass_inf, kh.real

    def r2(x, xh):
        return 1.0 - np.sum((x - xh) ** 2) / np.sum((x - x.mean()) ** 2)

    w, kd = _dense(c)
    wmax = float(c.omega.max())
    a = np.abs(c.frequency_response(wmax * np.geomspace(1.0, 100.0, 4000)))
    o = np.argsort(c.omega)
    kk, bb = np.abs(K[o]), K[o].real * np.sign(K[o][-1].real)
    start = 0
    if kk[-1] > kk[-2] or bb[-1] > bb[-2]:  # the data announce a resonance at ω_max
        fall = np.flatnonzero(np.diff(a) < 0)
        start = int(fall[0]) if fall.size else a.size - 1
    a = a[start:]
    return {
        "relerrK": float(np.linalg.norm(K - kh) / np.linalg.norm(K)),
        "R2A": float(r2(A, ah)), "R2B": float(r2(B, bh)),
        "stable": bool(np.all(np.linalg.eigvals(c.A).real < 0)),
        "min_re": float(kd.real.min() / np.abs(kd).max()),
        "peak": float(np.abs(kd).max() / np.abs(K).max()),
        "rise": float(np.max(a - np.minimum.accumulate(a)) / np.abs(K).max()),
    }


def _number(text):
    return float(text.rstrip("%")) / (100.0 if text.endswith("%") else 1.0)


def _check_reason(reason, m, c):
    """One printed shortfall against the recomputed numbers."""
    if g := re.fullmatch(r"relerrK ([\d.]+%) > tolerance ([\d.]+%)", reason):
        v, t = _number(g[1]), _number(g[2])
        assert v == pytest.approx(m["relerrK"], abs=5e-6) and v > t == TOL
    elif g := re.fullmatch(r"(R2[AB]) ([-\d.]+) < ([\d.]+)", reason):
        assert float(g[2]) == pytest.approx(m[g[1]], abs=5e-6) and m[g[1]] < float(g[3])
    elif g := re.fullmatch(r"max\|K̂\(jω\)\| = ([\d.e+-]+) max\|K\(jω_data\)\| > ([\d.]+) "
                           r"\(peak guard\)", reason):
        # printed to 3 significant figures; the dense grid reads a sharp peak to ~5e-7
        assert float(g[1]) == pytest.approx(m["peak"], rel=5e-3) and m["peak"] > GUARD
    elif g := re.fullmatch(r"\|K̂\(jω\)\| rises again past the band by ([\d.e+-]+) "
                           r"max\|K\(jω_data\)\| > ([\d.]+) \(a resonance beyond the data\)",
                           reason):
        assert float(g[1]) == pytest.approx(m["rise"], rel=5e-3, abs=1e-3)
        assert m["rise"] > RISE_PAST_BAND
    elif reason == "diagonal model not certified passive":
        assert c.is_diagonal and m["min_re"] < 0
    elif reason == "not stable":
        assert not m["stable"]
    else:
        raise AssertionError(f"unrecognised shortfall {reason!r}")


@pytest.mark.parametrize("name", ["capytaine/cylinder_finite_depth.nc",
                                  "capytaine/barge_6dof_deep.nc"])
def test_fit_prints_only_true_claims(data_dir, tmp_path, name):
    data = data_dir / name
    model = tmp_path / "m.nc"
    code, out, err = run(["fit", data, "-o", model])
    fit = cummins.read_model(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(data)
    rows = {g["key"]: g for g in map(ROW.match, out.splitlines()) if g}
    assert len(rows) == len(fit.couplings)
    short = {}
    for line in err.splitlines():
        if g := re.match(r"cummins: warning:   (\S+–\S+): (.*)$", line):
            short[g[1]] = g[2].split("; ")
    assert code == (1 if short else 0)
    for key, c in fit.couplings.items():
        name_ = "–".join(key)
        r, m = rows[name_], _recomputed(c, hydro, fit.symmetric)
        # the table
        assert _number(r["relerrK"] + "%") == pytest.approx(m["relerrK"], abs=5e-6), name_
        for k in ("R2A", "R2B"):
            assert float(r[k]) == pytest.approx(m[k], abs=5e-6), (name_, k)
        assert (r["stable"] == "yes") == m["stable"], name_
        if c.is_diagonal:
            # passive "yes": the dense grid finds no Re K̂ < 0 beyond rounding (1e-9 of the
            # peak); "NO": it finds one
            assert (r["passive"] == "yes") == (m["min_re"] >= -1e-9), (name_, m["min_re"])
        # "data not causal (free poles fit X %)": only where the tolerance was missed, and
        # the free-pole fit is CAUSALITY_FACTOR times better than the stable model's misfit
        # recomputed here (unweighted default: its cost is relerrK on the fitted points)
        if g := re.search(r"data not causal \(free poles fit ([\d.]+) %\)", r["rest"]):
            caus = c.info["causality"]
            assert float(g[1]) / 100 == pytest.approx(caus["cost_free_poles"], abs=5e-5)
            assert caus["cost_stable"] == pytest.approx(m["relerrK"], rel=1e-6)
            assert caus["cost_free_poles"] * CAUSALITY_FACTOR < m["relerrK"] and m["relerrK"] > TOL
            assert caus["unstable_poles"]
        # the shortfalls: each printed one is true, and where none is printed all are met
        for reason in short.get(name_, []):
            _check_reason(reason, m, c)
        if name_ not in short:
            assert m["stable"] and m["relerrK"] <= TOL and m["peak"] <= GUARD * (1 + 1e-6)
            assert m["R2A"] >= R2_MIN and m["R2B"] >= R2_MIN and m["rise"] <= RISE_PAST_BAND + 1e-3
            if c.is_diagonal:
                assert m["min_re"] >= -1e-9


def test_skipped_dofs_and_couplings_are_said_with_their_own_rule(data_dir, tmp_path):
    # a WAMIT hemisphere: roll, pitch and yaw about its centre move no water. The fit says so
    # with the numbers of that rule, recomputed here from the file; the weak-coupling rule
    # (a fraction of sqrt(max|K_ii| max|K_jj|)) is not claimed for them
    from cummins.identify.prepare import noise_dofs

    data = data_dir / "wec_sim_sphere" / "sphere.1"
    consts = ["--rho", "1000", "--g", "9.80665", "--ulen", "1"]
    code, out, err = run(["fit", data, *consts, "-o", tmp_path / "m.nc"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = cummins.read_hydro(data, rho=1000, g=9.80665, ulen=1)
    noise = noise_dofs(hydro)
    line = next(x for x in err.splitlines() if "radiate nothing" in x)
    said = dict(re.findall(r"(\w+) \(([-\d.e+]+)\)", line.split("couplings:")[1]))
    assert set(said) == set(noise) == {"Roll", "Pitch", "Yaw"}
    for d, v in said.items():
        assert float(v) == pytest.approx(noise[d], rel=0.05)  # printed to 2 digits
    assert not any("as numerical noise" in x for x in err.splitlines())
    fit = cummins.read_model(tmp_path / "m.nc")
    assert set(fit.couplings) == {("Surge", "Surge"), ("Sway", "Sway"), ("Heave", "Heave")}
