"""python-control and scipy.signal objects: their responses against the model's own."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.signal
from known_fits import assemble, read_quietly, real_fit, transfer

from cummins.interop import siso_couplings, to_control, to_scipy
from cummins.timedomain import cummins_model, simulate

control = pytest.importorskip("control")

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
W = np.logspace(-2, 2, 200)


@pytest.fixture(scope="module")
def barge(data_dir):
    return read_quietly(data_dir / "capytaine" / "barge_6dof_deep.nc")


@pytest.fixture(scope="module")
def fit(data_dir):
    """cummins' own fit of the barge (not reciprocal to 1 %, so both triangles are fitted)."""
    return real_fit(data_dir / "capytaine" / "barge_6dof_deep.nc")


def _close(H, K, tol=1e-10):
    return np.abs(H - K).max() <= tol * np.abs(K).max()


def test_single_coupling(fit):
    cf = fit.get("Surge", "Pitch")
    K = np.polyval(cf.num, 1j * W) / np.polyval(cf.den, 1j * W)
    sysc = to_control(cf)
    assert sysc.input_labels == ["v_Pitch"] and sysc.output_labels == ["mu_Surge"]
    assert _close(sysc(1j * W), K)
    s = to_scipy(cf)  # (scipy's freqresp goes through a polynomial form; evaluate the matrices)
    H = np.array(
        [(s.C @ np.linalg.solve(1j * w * np.eye(s.A.shape[0]) - s.A, s.B) + s.D)[0, 0] for w in W]
    )
    assert _close(H, K)


def test_radiation_model_mimo(fit):
    K = transfer(fit, W)  # (nw, i, j) from num/den
    for obj in (fit, assemble(fit)):
        sysc = to_control(obj)
        H = np.moveaxis(sysc(1j * W), 2, 0)
        assert _close(H, K)
        assert sysc.input_labels == [f"v_{d}" for d in DOFS]
        s = to_scipy(obj)
        Hs = np.stack([s.C @ np.linalg.solve(1j * w * np.eye(s.A.shape[0]) - s.A, s.B) for w in W])
        assert _close(Hs, K)
    # the structural SISO extraction used by the file writers gives back each coupling
    _, cpl = siso_couplings(assemble(fit))
    for (i, j), (A, B, C, _) in cpl.items():
        a, b = DOFS.index(i), DOFS.index(j)
        H = np.array([(C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B))[0, 0] for w in W])
        assert A.shape[0] == fit.get(i, j).order and _close(H, K[:, a, b])


def test_whole_cummins_model(fit, barge):
    model = cummins_model(fit, barge)
    sysc = to_control(model)
    # displacement / force = [-w^2 (M + A_inf) + jw K̂(jw) + G]^-1, eq. (4) in the frequency domain
    K = transfer(fit, W)
    Mt = model.mass + model.added_mass_inf
    ref = np.stack(
        [np.linalg.inv(-(w**2) * Mt + 1j * w * K[k] + model.stiffness) for k, w in enumerate(W)]
    )
    H = np.moveaxis(sysc(1j * W), 2, 0)[:, :6, :]
    assert _close(H, ref, 1e-8)  # inversion of a matrix with 1e6..1e12 entries: cond ~1e2..1e4
    # time domain: python-control's forced_response (input linear between samples) equals
    # cummins.simulate with the same first-order hold
    t = np.linspace(0.0, 120.0, 1201)
    F = np.zeros((t.size, 6))
    F[:, 2] = 1e6 * np.sin(0.6 * t)
    F[:, 4] = 5e7 * np.sin(0.45 * t + 0.3)
    F[:, 0] = 2e5 * np.cos(0.8 * t)
    res = control.forced_response(sysc, T=t, U=F.T)
    sim = simulate(model, t, force=F, hold="foh")
    x = sim["displacement"].transpose("time", ...).values
    v = sim["velocity"].transpose("time", ...).values
    # both integrate the same LTI system exactly for this hold: only round-off differs
    for k in range(6):
        assert np.abs(res.outputs[k] - x[:, k]).max() <= 1e-8 * np.abs(x[:, k]).max()
        assert np.abs(res.outputs[6 + k] - v[:, k]).max() <= 1e-8 * np.abs(v[:, k]).max()
    ys = scipy.signal.lsim(to_scipy(model), F, t, interp=True)[1]
    assert np.abs(ys[:, 2] - x[:, 2]).max() <= 1e-8 * np.abs(x[:, 2]).max()


def test_control_is_optional(fit, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=r"pip install cummins\[control\]"):
        to_control(fit)
    assert to_scipy(fit) is not None


def test_rejects_other_objects():
    from cummins.errors import ModelError

    with pytest.raises(ModelError, match="expected a RadiationFit"):
        to_scipy(np.eye(2))
