"""Compact realisation (issue 8): common poles per group of coupled DOFs."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cummins.hydro import build_hydro
from cummins.identify.compact import fit_compact
from cummins.models import RadiationModel
from cummins.realize import realize

POLES = np.array([-0.1 + 0.5j, -0.1 - 0.5j, -0.3 + 1.2j, -0.3 - 1.2j])


def common_pole_truth() -> RadiationModel:
    """2-DOF K̂ (surge, pitch magnitudes) whose three couplings share one denominator."""
    D1, D2 = np.real(np.poly(POLES[:2])), np.real(np.poly(POLES[2:]))
    den = np.polymul(D1, D2)

    def num(r1: float, r2: float) -> np.ndarray:
        # r1 s/D1 + r2 s/D2 over D1·D2: passive for r1, r2 > 0 (sum of positive-real terms)
        return np.polyadd(r1 * np.polymul([1.0, 0.0], D2), r2 * np.polymul([1.0, 0.0], D1))

    nums = {
        (0, 0): 1e6 * num(1.0, 0.5),
        (1, 1): 1e10 * num(0.4, 1.0),
        (0, 1): 3e7 * num(0.5, -0.3),
    }
    blocks = []
    for j in range(2):
        for i in range(2):
            A, B, C, _ = realize(nums[(min(i, j), max(i, j))], den)
            blocks.append((i, j, A, B, C))
    n = sum(b[2].shape[0] for b in blocks)
    A = np.zeros((n, n))
    Bm = np.zeros((n, 2))
    Cm = np.zeros((2, n))
    k = 0
    sd = []
    for i, j, Ab, Bb, Cb in blocks:
        m = Ab.shape[0]
        A[k : k + m, k : k + m] = Ab
        Bm[k : k + m, j] = Bb[:, 0]
        Cm[i, k : k + m] = Cb[0]
        sd += [j] * m
        k += m
    return RadiationModel(
        A=A, B=Bm, C=Cm, D=np.zeros((2, 2)), dofs=("Surge", "Pitch"), state_dof=sd
    )


def _hydro_from(model, w, ainf):
    K = model.frequency_response(w)
    return build_hydro(w, np.imag(K / w[:, None, None]) + ainf[None], np.real(K), list(model.dofs),
                       added_mass_inf=ainf)


def test_known_truth_common_poles():
    """Three couplings with one common 4th-order denominator: order 4 recovers them exactly."""
    truth = common_pole_truth()
    w = np.geomspace(0.05, 5.0, 80)
    ainf = np.diag([2e5, 3e9])
    hydro = _hydro_from(truth, w, ainf)
    m = fit_compact(hydro, order=4)
    assert m.n_states == 8  # 4 per DOF, against 4 + 4 + 2·4 = 16 per coupling
    wt = np.geomspace(1e-3, 1e2, 500)
    Ht, Hm = truth.frequency_response(wt), m.frequency_response(wt)
    # noise-free data of a model in the class: recovered to roundoff of the LS (1e-8 relative)
    assert np.abs(Hm - Ht).max() < 1e-8 * np.abs(Ht).max()
    np.testing.assert_allclose(Hm[:, 0, 1], Hm[:, 1, 0], rtol=1e-12)  # one residue set per pair
    assert np.abs(m.C @ np.linalg.solve(m.A, m.B)).max() < 1e-10 * np.abs(Ht).max()  # K̂(0) = 0
    fitted = np.sort_complex(np.array(m.info["groups"][0]["poles"]) @ np.array([1, 1j]))
    np.testing.assert_allclose(fitted, np.sort_complex(POLES[POLES.imag > 0]), rtol=1e-8)
    for e in m.info["per_coupling"].values():
        assert e["relerrK"] < 1e-8


def _compare(hydro, name):
    from cummins.identify import fit_radiation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # data-quality warnings of the readers are not ours
        ref = fit_radiation(hydro, passivity="diagonal")
    m = fit_compact(hydro, reference=ref)
    per = m.info["per_coupling"]
    print(f"\n{name}: states compact {m.n_states}  per-coupling {m.info['reference_states']}")
    for k, e in per.items():
        print(f"  {k:>14s}  compact n={e['order']:2d} relerrK {e['relerrK']:.3%}   "
              f"per-coupling n={e['reference_order']:2d} relerrK {e['reference_relerrK']:.3%}")
    assert m.n_states < m.info["reference_states"]
    for k, e in per.items():
        assert e["relerrK"] <= e["reference_relerrK"], k
    assert np.all(np.linalg.eigvals(m.A).real < 0)
    H = m.frequency_response(np.geomspace(1e-3, 10, 50))
    # reciprocal: the same residues and column realisations (to roundoff of the evaluation)
    np.testing.assert_allclose(H, np.swapaxes(H, 1, 2), rtol=1e-12, atol=1e-12 * np.abs(H).max())
    return m


@pytest.mark.slow
def test_semisub_fewer_states_equal_or_better(data_dir):
    from cummins import read_hydro

    _compare(read_hydro(data_dir / "mss" / "semisub" / "semisub.1"), "semisub")


@pytest.mark.slow
def test_barge_fewer_states_equal_or_better(data_dir):
    from cummins import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = read_hydro(data_dir / "capytaine" / "barge_6dof_deep.nc")
    _compare(hydro, "barge")


def test_reference_with_only_the_lower_triangle_fitted():
    """A non-symmetric reference that fitted (Pitch, Surge) but not (Surge, Pitch).

    fit_compact used to fail with AttributeError on the missing (Surge, Pitch) side; it now
    measures that side against the reference coupling it took the frequencies from.
    """
    from cummins.identify import fit_radiation

    truth = common_pole_truth()
    w = np.geomspace(0.05, 5.0, 80)
    hydro = _hydro_from(truth, w, np.diag([2e5, 3e9]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # data-quality warnings are not what is tested here
        ref = fit_radiation(hydro, passivity="diagonal", symmetric=False,
                            couplings=[("Surge", "Surge"), ("Pitch", "Pitch"), ("Pitch", "Surge")])
    assert not ref.symmetric and ("Surge", "Pitch") not in ref.couplings
    m = fit_compact(hydro, reference=ref)
    per = m.info["per_coupling"]
    lower = ref.couplings[("Pitch", "Surge")]
    assert per["Surge,Pitch"]["reference_order"] == lower.order
    assert per["Surge,Pitch"]["reference_relerrK"] == lower.metrics["relerrK"]
    for e in per.values():
        assert e["relerrK"] < 1e-8  # noise-free data of a model in the class (as above)


@pytest.mark.parametrize("predict", [False, True])
@pytest.mark.parametrize("ratios, lowest", [
    # two cylinders' surge-heave-pitch, orders 12-24 (worst relerrK / target, measured)
    ([30.1, 26.2, 12.3, 10.3, 5.23, 4.19, 3.72, 2.79, 1.26, 1.004, 0.766, 0.807, 0.778], 22),
    # meets its targets from the first order; from the second; never (the last is returned)
    ([0.5] * 13, 12), ([2.0] + [0.5] * 12, 13), ([9.0 - 0.5 * k for k in range(13)], 24),
    # a plateau after a fall, then a fall (no prediction from a ratio that does not fall)
    ([8.0, 4.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 0.9, 0.8, 0.7, 0.6, 0.5], 20),
])
def test_order_search_finds_the_lowest_order_that_meets_the_targets(ratios, lowest, predict):
    """Orders 12-24, step 2, targets met where the ratio is at most 1 (monotone here): the
    lowest order that meets them, with or without the prediction; with it, in fewer fits on
    the geometric fall of the two cylinders (5 fits: 12, 14, 20, 22, 21, against 7)."""
    from cummins.identify.compact import _search_orders

    orders = list(range(12, 25))
    calls = []

    def judged(n):
        calls.append(n)
        r = ratios[n - 12]
        return (n, None, None, {"worst": r}, r <= 1.0, None)

    best = _search_orders(judged, orders, 2, predict, lambda res: res[3]["worst"])
    assert best[0] == lowest
    assert len(set(calls)) == len(calls)  # no order fitted twice
    if ratios[0] == 30.1:
        assert calls == ([12, 14, 20, 22, 21] if predict else [12, 14, 16, 18, 20, 22, 21])
