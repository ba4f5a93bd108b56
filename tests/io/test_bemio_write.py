"""WEC-Sim BEMIO .h5 export of the Capytaine barge, checked against WEC-Sim's readers."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from known_fits import known_fit, read_quietly, real_fit, transfer

from cummins import read_bemio
from cummins.errors import HydroDataError, HydroDataWarning
from cummins.hydro import nonzero_couplings
from cummins.io.bemio_write import write_bemio_h5
from cummins.kernels import impulse_response

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
W = np.logspace(-2, 2, 200)


@pytest.fixture(scope="module")
def barge(data_dir):
    return read_quietly(data_dir / "capytaine" / "barge_6dof_deep.nc")


@pytest.fixture(scope="module")
def fit(data_dir):
    """cummins' own fit of the barge (not reciprocal to 1 %, so both triangles are fitted)."""
    return real_fit(data_dir / "capytaine" / "barge_6dof_deep.nc")


@pytest.fixture(scope="module")
def h5(fit, barge, tmp_path_factory):
    return write_bemio_h5(barge, fit, tmp_path_factory.mktemp("bemio") / "barge.h5")


def test_tree_shapes_and_attributes(h5, fit, barge):
    nw, nb = barge.sizes["omega"], barge.sizes["wave_direction"]
    omax = max(f.order for f in fit.couplings.values())
    with h5py.File(h5, "r") as f:
        t = f["body1/hydro_coeffs/radiation_damping/impulse_response_fun/t"][:, 0]
    nt = t.size
    # the IRF grid resolves the shortest data period (20 points), up to at most the longest
    w = barge["omega"].values
    assert nt >= 1001 and t[1] <= 2 * np.pi / (20 * w.max()) * (1 + 1e-12)
    assert t[-1] <= 2 * np.pi / w.min() * (1 + 1e-12)
    expect = {
        "bem_data/code": (),
        "simulation_parameters/scaled": (1, 1),
        "simulation_parameters/g": (1, 1),
        "simulation_parameters/rho": (1, 1),
        "simulation_parameters/w": (nw, 1),
        "simulation_parameters/T": (nw, 1),
        "simulation_parameters/wave_dir": (nb, 1),
        "simulation_parameters/water_depth": (),  # the string 'infinite' (deep water)
        "body1/properties/name": (),
        "body1/properties/body_number": (1, 1),
        "body1/properties/cg": (3, 1),
        "body1/properties/cb": (3, 1),
        "body1/properties/disp_vol": (1, 1),
        "body1/properties/dof": (1, 1),
        "body1/properties/dof_start": (1, 1),
        "body1/properties/dof_end": (1, 1),
        "body1/hydro_coeffs/linear_restoring_stiffness": (6, 6),
        "body1/hydro_coeffs/added_mass/all": (6, 6, nw),
        "body1/hydro_coeffs/added_mass/inf_freq": (6, 6),
        "body1/hydro_coeffs/radiation_damping/all": (6, 6, nw),
        "body1/hydro_coeffs/radiation_damping/impulse_response_fun/K": (6, 6, nt),
        "body1/hydro_coeffs/radiation_damping/impulse_response_fun/t": (nt, 1),
        "body1/hydro_coeffs/radiation_damping/impulse_response_fun/w": (nw, 1),
        "body1/hydro_coeffs/radiation_damping/state_space/A/all": (6, 6, omax, omax),
        "body1/hydro_coeffs/radiation_damping/state_space/B/all": (6, 6, omax, 1),
        "body1/hydro_coeffs/radiation_damping/state_space/C/all": (6, 6, 1, omax),
        "body1/hydro_coeffs/radiation_damping/state_space/D/all": (6, 6),
        "body1/hydro_coeffs/radiation_damping/state_space/it": (6, 6),
        "body1/hydro_coeffs/radiation_damping/state_space/r2t": (6, 6),
        "body1/hydro_coeffs/radiation_damping/state_space/conv": (6, 6),
        "body1/hydro_coeffs/excitation/re": (6, nb, nw),
        "body1/hydro_coeffs/excitation/im": (6, nb, nw),
        "body1/hydro_coeffs/excitation/mag": (6, nb, nw),
        "body1/hydro_coeffs/excitation/phase": (6, nb, nw),
    }
    found = {}
    with h5py.File(h5, "r") as f:
        f.visititems(lambda k, v: found.update({k: v}) if isinstance(v, h5py.Dataset) else None)
        assert set(found) == set(expect)
        for key, shape in expect.items():
            d = found[key]
            assert d.shape == shape, key
            for att in ("description", "units"):
                assert isinstance(d.attrs[att], bytes) and d.attrs[att], (key, att)
        assert f["simulation_parameters/water_depth"][()] == b"infinite"
        assert f["simulation_parameters/wave_dir"].attrs["units"] == b"deg"
        assert f["body1/hydro_coeffs/excitation/phase"].attrs["units"] == b"rad"


def test_values_redimensionalise_to_the_source(h5, fit, barge):
    rho, g = barge.attrs["rho"], barge.attrs["g"]
    w = barge["omega"].values
    with h5py.File(h5, "r") as f:
        hc = f["body1/hydro_coeffs"]
        sp = f["simulation_parameters"]
        assert sp["scaled"][0, 0] == 0 and sp["rho"][0, 0] == rho and sp["g"][0, 0] == g
        np.testing.assert_array_equal(sp["w"][:, 0], w)
        np.testing.assert_allclose(sp["T"][:, 0], 2 * np.pi / w, rtol=1e-15)
        np.testing.assert_allclose(sp["wave_dir"][:, 0], np.degrees(barge["wave_direction"].values))
        # BEMIO (normalizeBEM / bodyClass): A = rho all, B = rho w all, C = rho g K, X = rho g x
        A = np.moveaxis(hc["added_mass/all"][()], 2, 0) * rho
        B = np.moveaxis(hc["radiation_damping/all"][()], 2, 0) * rho * w[:, None, None]
        np.testing.assert_allclose(A, barge["added_mass"].values, rtol=1e-14, atol=0)
        np.testing.assert_allclose(B, barge["radiation_damping"].values, rtol=1e-14, atol=0)
        np.testing.assert_allclose(
            hc["added_mass/inf_freq"][()] * rho, fit.added_mass_inf, rtol=1e-14
        )
        np.testing.assert_allclose(hc["linear_restoring_stiffness"][()] * rho * g,
                                   barge["hydrostatic_stiffness"].values, rtol=1e-14, atol=0)
        x = hc["excitation/re"][()] + 1j * hc["excitation/im"][()]
        X = np.conj(x.transpose(2, 1, 0)) * rho * g  # e^{+iωt} -> cummins' e^{-iωt}
        np.testing.assert_allclose(X, barge["excitation_force"].values, rtol=1e-14, atol=0)
        np.testing.assert_allclose(
            hc["excitation/mag"][()] * np.exp(1j * hc["excitation/phase"][()]),
            x,
            rtol=1e-12,
            atol=1e-12 * np.abs(x).max(),
        )


def _wecsim_state_space(hc, rho):
    """WEC-Sim's bodyClass.irfInfAddedMassAndDamping assembly (one body, no B2B).

    In 0-based form.
    """
    it = hc["state_space/it"][()].astype(int)
    sA, sB, sC = (hc[f"state_space/{k}/all"][()] for k in "ABC")
    Af = np.zeros((0, 0))
    Bf = np.zeros((0, 6))
    Cf = np.zeros((6, 0))
    for ii in range(6):
        for jj in range(6):
            k = it[ii, jj]
            n0 = Af.shape[0]
            Af = np.block([[Af, np.zeros((n0, k))], [np.zeros((k, n0)), sA[ii, jj, :k, :k]]])
            col = np.zeros((k, 6))
            col[:, jj] = sB[ii, jj, :k, 0]
            Bf = np.vstack([Bf, col])
            row = np.zeros((6, k))
            row[ii] = sC[ii, jj, 0, :k]
            Cf = np.hstack([Cf, row])
    return Af, Bf, Cf * rho


def test_state_space_reproduces_each_coupling(h5, fit, barge):
    rho = barge.attrs["rho"]
    K = transfer(fit, W)
    with h5py.File(h5, "r") as f:
        hc = f["body1/hydro_coeffs/radiation_damping"]
        it = hc["state_space/it"][()]
        for i, di in enumerate(DOFS):
            for j, dj in enumerate(DOFS):
                cf = fit.get(di, dj)
                assert it[i, j] == (cf.order if cf is not None else 0)
                assert hc["state_space/conv"][i, j] == (cf is not None)
                if cf is None:
                    continue
                k = cf.order
                A = hc["state_space/A/all"][i, j, :k, :k]
                B = hc["state_space/B/all"][i, j, :k, :]
                C = hc["state_space/C/all"][i, j, :, :k] * rho  # bodyClass: C .* rho
                H = np.array([(C @ np.linalg.solve(1j * w * np.eye(k) - A, B))[0, 0] for w in W])
                assert np.abs(H - K[:, i, j]).max() <= 1e-10 * np.abs(K[:, i, j]).max()
                # zero padding beyond the order, as BEMIO writes it
                assert not hc["state_space/A/all"][i, j, k:, :].any()
        # the whole MIMO system as WEC-Sim builds it
        Af, Bf, Cf = _wecsim_state_space(hc, rho)
        H = np.stack([Cf @ np.linalg.solve(1j * w * np.eye(Af.shape[0]) - Af, Bf) for w in W])
        assert np.abs(H - K).max() <= 1e-10 * np.abs(K).max()
        r2 = hc["state_space/r2t"][()]
        assert np.all(r2 <= 1.0) and np.all(r2[it == 0] == 0)
        # the IRF that WEC-Sim also reads: K(t)/rho of the same models
        t = hc["impulse_response_fun/t"][:, 0]
        Kt = hc["impulse_response_fun/K"][()] * rho
    ref = impulse_response(fit, t)
    ref = np.asarray(getattr(ref, "values", ref))
    if ref.shape[0] == t.size:
        ref = np.moveaxis(ref, 0, -1)
    assert np.abs(Kt - ref).max() <= 1e-9 * np.abs(ref).max()


def test_read_back_with_cummins_reader(h5, fit, barge):
    with pytest.warns(HydroDataWarning, match=r"\(Sway, Roll\)"):  # the data's own asymmetry
        back = read_bemio(h5)
    for var in ("added_mass", "radiation_damping", "excitation_force", "hydrostatic_stiffness"):
        np.testing.assert_allclose(back[var].values, barge[var].values, rtol=1e-13,
                                   atol=1e-13 * np.abs(barge[var].values).max(), err_msg=var)
    np.testing.assert_allclose(back["wave_direction"].values, barge["wave_direction"].values)
    # read_bemio keeps inf_freq of non-WAMIT files apart as an estimate; here it is the fit's A∞
    np.testing.assert_allclose(
        back["added_mass_inf_estimate"].values, fit.added_mass_inf, rtol=1e-14
    )


def test_refuses_bad_input_and_existing_files(h5, fit, barge, tmp_path):
    with pytest.raises(FileExistsError):
        write_bemio_h5(barge, fit, h5)
    sub = barge.sel(influenced_dof=["Heave"], radiating_dof=["Heave"])
    with pytest.raises(HydroDataError, match="6 rigid-body DOFs per body"):
        write_bemio_h5(sub, fit, tmp_path / "x.h5")
    assert list(tmp_path.iterdir()) == []


def test_failure_while_writing_leaves_no_file(fit, barge, tmp_path, monkeypatch):
    import cummins.io.bemio_write as bw

    calls = []

    def failing_put(group, name, *args):
        calls.append(name)
        if len(calls) == 12:  # part-way through the tree
            raise OSError("disk full")
        return real_put(group, name, *args)

    real_put = bw._put
    monkeypatch.setattr(bw, "_put", failing_put)
    with pytest.raises(OSError, match="disk full"):
        write_bemio_h5(barge, fit, tmp_path / "x.h5")
    assert list(tmp_path.iterdir()) == []


def _wecsim_assembly(hc, rho, cols):
    """bodyClass's loop over (ii, jj) with MATLAB's growth: B gains column jj and C row ii only
    when a cell with states is met (an all-zero last row/column would leave them short)."""
    it = hc["state_space/it"][()].astype(int)
    sA, sB, sC = (hc[f"state_space/{k}/all"][()] for k in "ABC")
    blocks, n_rows, n_cols = [], 0, 0
    for ii in range(it.shape[0]):
        for jInd, jj in enumerate(cols):
            k = it[ii, jj]
            if k:
                blocks.append((ii, jInd, sA[ii, jj, :k, :k], sB[ii, jj, :k, 0], sC[ii, jj, 0, :k]))
                n_rows, n_cols = max(n_rows, ii + 1), max(n_cols, jInd + 1)
    N = sum(b[2].shape[0] for b in blocks)
    Af, Bf, Cf = np.zeros((N, N)), np.zeros((N, n_cols)), np.zeros((n_rows, N))
    s = 0
    for ii, jInd, A, B, C in blocks:
        k = A.shape[0]
        Af[s : s + k, s : s + k], Bf[s : s + k, jInd], Cf[ii, s : s + k] = A, B, C
        s += k
    return Af, Bf, Cf * rho


def test_two_bodies_body_to_body_and_empty_yaw(data_dir, tmp_path):
    """Two coupled cylinders (12 DOF): yaw is identically zero (axisymmetric bodies), so the
    last row and column of each body have no coupling; WEC-Sim must still get 6 rows and all
    columns."""
    hydro = read_quietly(data_dir / "capytaine" / "two_cylinders_deep.nc")
    dofs = [str(d) for d in hydro["influenced_dof"].values]
    pairs = [(i, j) for i, j in nonzero_couplings(hydro) if dofs.index(i) <= dofs.index(j)]
    scale = np.abs(np.diagonal(hydro["radiation_damping"].values, axis1=1, axis2=2)).max(axis=0)
    fit = known_fit(dofs, pairs, np.where(scale > 0, scale, 1.0), seed=2)
    path = write_bemio_h5(hydro, fit, tmp_path / "two.h5")
    rho = hydro.attrs["rho"]
    w50 = W[::4]  # 400 states: 50 frequencies keep the test short
    K = transfer(fit, w50)
    with h5py.File(path, "r") as f:
        for b in range(2):
            hc = f[f"body{b + 1}/hydro_coeffs/radiation_damping"]
            assert f[f"body{b + 1}/hydro_coeffs/added_mass/all"].shape == (
                6,
                12,
                hydro.sizes["omega"],
            )
            assert f[f"body{b + 1}/properties/dof_start"][0, 0] == 6 * b + 1
            rows = slice(6 * b, 6 * b + 6)
            for cols in (list(range(12)), list(range(6 * b, 6 * b + 6))):  # B2B on / off
                Af, Bf, Cf = _wecsim_assembly(hc, rho, cols)
                assert Bf.shape[1] == len(cols) and Cf.shape[0] == 6
                eye = np.eye(Af.shape[0])
                H = np.stack([Cf @ np.linalg.solve(1j * w * eye - Af, Bf) for w in w50])
                ref = K[:, rows][:, :, cols]
                assert np.abs(H - ref).max() <= 1e-10 * np.abs(ref).max()
            # the filler cells are one-state zero models, flagged conv = 0
            assert (
                hc["state_space/it"][5, 6 * b + 5] == 1
                and hc["state_space/conv"][5, 6 * b + 5] == 0
            )
    with pytest.warns(HydroDataWarning):  # the data's own small asymmetries
        back = read_bemio(path)
    np.testing.assert_allclose(back["added_mass"].values, hydro["added_mass"].values, rtol=1e-13)
