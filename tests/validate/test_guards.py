"""The peak guard looks at the model's own resonances, not only at a grid."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from cummins.identify.core import GUARD_FACTOR, GUARD_GRID, guard_frequencies, peak_ratio
from cummins.lti import evaluate

IEA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "iea15_umainesemi"
IEA_FILE = IEA / "IEA-15-240-RWT-UMaineSemi.1"


def _dense_max(num, den) -> float:
    """max|K̂(jω)| by brute force: 200 000 log-spaced points and ±3 half-widths σ = |Re p| in
    steps of 0.002 σ around every pole pair. Near a pair |K̂| ∝ (1 + x²)^{-1/2} (x = offset in
    half-widths), so this grid reads its peak to within (0.001)²/2 = 5e-7 relative; the log
    grid (spacing 8e-5) reads a broad peak of width ≥ 1 % to better than 1e-5."""
    p = np.roots(den)
    p = p[p.imag > 0]
    k = np.linspace(-3.0, 3.0, 3001)
    w = np.concatenate([np.geomspace(1e-4, 1e3, 200_000), (p.imag[:, None] + k * np.abs(p.real)[:, None]).ravel()])
    return float(np.abs(evaluate(num, den, w[w > 0])).max())


def test_peak_ratio_sees_a_resonance_between_grid_points():
    """K̂(s) = c s/(s² + 2ζω₀ s + ω₀²) with ζ = 1e-6 peaks at ω₀ at exactly c/(2ζω₀) (its real
    part there is the whole of it); ω₀ is put midway between two GUARD_GRID points."""
    i = int(np.searchsorted(GUARD_GRID, 4.0))
    w0 = float(np.sqrt(GUARD_GRID[i] * GUARD_GRID[i + 1]))
    zeta, c = 1e-6, 1.0
    num = np.array([c, 0.0])
    den = np.array([1.0, 2.0 * zeta * w0, w0**2])
    exact = c / (2.0 * zeta * w0)
    grid_only = float(np.abs(evaluate(num, den, GUARD_GRID)).max())
    assert grid_only < 0.01 * exact  # the grid alone misses the peak by two decades
    # the peak of the pair lies within O(ζ² ω₀) of ω₀, so ν = ω₀√(1 − ζ²) is on it to ~1e-12
    assert peak_ratio(num, den, np.array([1.0])) == pytest.approx(exact, rel=1e-9)
    assert np.any(np.isclose(guard_frequencies(den), w0 * np.sqrt(1 - zeta**2), rtol=1e-14, atol=0))


@pytest.fixture(scope="module")
def iea():
    if not IEA_FILE.exists():
        pytest.skip(f"{IEA_FILE} not present")
    import cummins

    with warnings.catch_warnings():
        # the file's own warnings (non-reciprocal damping, one negative B66), measured and
        # described in its README
        warnings.simplefilter("ignore")
        # ρ = 1025 kg/m³, g = 9.80665 m/s², ULEN = 1 m: the .out.wamit beside the file
        return cummins.read_hydro(IEA_FILE, rho=1025.0, g=9.80665, ulen=1.0)


def _data_kernel_max(hydro, i, j, omega) -> float:
    from cummins.kernels import kernel_frequency_response

    K = kernel_frequency_response(hydro).sel(influenced_dof=i, radiating_dof=j)
    K = K.sel(omega=np.asarray(omega), method="nearest")
    return float(np.abs(K.values).max())


def test_iea_semi_heave_pitch_spike_is_seen(iea):
    """IEA 15 MW semi, heave–pitch at order 5: two pole pairs with ζ ≈ 5.5e-5 (4.85 rad/s) and
    4.1e-4 (3.50 rad/s). GUARD_GRID alone reads a peak below the data's maximum; the model
    really peaks at several times it, and peak_ratio reports the true peak."""
    from cummins.identify.radiation import fit_coupling

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = fit_coupling(iea, "Heave", "Pitch", order=5)
    kmax = _data_kernel_max(iea, "Heave", "Pitch", c.omega)
    p = np.roots(c.den)
    zeta = -p.real / np.abs(p)
    assert zeta.min() < 1e-4  # the sharp pair this test is about
    grid_only = float(np.abs(evaluate(c.num, c.den, GUARD_GRID)).max()) / kmax
    true = _dense_max(c.num, c.den) / kmax
    assert grid_only < GUARD_FACTOR < true
    assert peak_ratio(c.num, c.den, np.array([kmax])) == pytest.approx(true, rel=1e-5)
    assert c.info["peak_ratio"] == pytest.approx(peak_ratio(c.num, c.den, np.array([kmax])), rel=1e-6)


@pytest.mark.slow
def test_iea_semi_default_fits_report_their_true_peak(iea):
    """Every default fit of the IEA semi: the peak the guard computes is the dense-grid peak,
    to the resolution of GUARD_GRID for broad peaks (spacing h = 0.4 % in ω: a peak of relative
    width ≥ 10 % is read to within (h/0.1)²/2 ≈ 1e-3) and never above it."""
    from cummins.identify.radiation import fit_radiation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_radiation(iea, passivity="diagonal")
    for (i, j), c in fit.couplings.items():
        pk, true = peak_ratio(c.num, c.den, np.ones(1)), _dense_max(c.num, c.den)
        # above it only by what the brute-force grid itself misses of a sharp peak (≤ 5e-7)
        assert (1.0 - 1e-3) * true <= pk <= (1.0 + 1e-6) * true, (i, j)
