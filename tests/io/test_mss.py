"""MSS vessel reader: axes, A∞/A(0) detection, ShipX files, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io

import cummins
from cummins.errors import FileFormatError, HydroDataWarning

T = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])  # MSS (z down, y stbd) -> WAMIT (z up, y port)


def _raw(path: Path) -> dict:
    return scipy.io.loadmat(str(path), simplify_cells=True)["vessel"]


def test_semisub_axes_converted(data_dir: Path):
    p = data_dir / "mss" / "semisub" / "semisub.mat"
    ds = cummins.read_mss(p)
    raw = _raw(p)
    # Sway-roll coupling changes sign (T2*T4 = -1), heave-heave does not (T3*T3 = +1).
    a24 = ds["added_mass_inf"].sel(influenced_dof="Sway", radiating_dof="Roll").item()
    assert raw["A"][1, 3, -1] != 0 and a24 == -raw["A"][1, 3, -1]
    assert ds["added_mass_inf"].values[2, 2] == raw["A"][2, 2, -1]
    # In z-up axes with z_g = -0.5 m (WAMIT .out), M15 = m z_g < 0 (Capytaine's rigid-body
    # mass matrix); MSS (z down) stores +m*0.5.
    m15 = ds["inertia_matrix"].sel(influenced_dof="Surge", radiating_dof="Pitch").item()
    assert m15 == pytest.approx(51979800 * -0.5) and raw["MRB"][0, 4] > 0
    assert ds.attrs["rho"] == 1025 and ds.attrs["g"] == 9.81
    assert ds.attrs["source_format"] == "mss"
    assert "excitation_force" not in ds  # see read_mss Notes


def test_wamit_derived_files_have_zero_and_inf(data_dir: Path):
    p = data_dir / "mss" / "semisub" / "semisub.mat"
    ds = cummins.read_mss(p)
    raw = _raw(p)
    # freqs = [0, 29 finite, 10 (placeholder)]: 29 finite frequencies remain
    assert raw["freqs"][0] == 0 and raw["freqs"][-1] == 10 and ds.sizes["omega"] == 29
    np.testing.assert_array_equal(ds["omega"].values, raw["freqs"][1:-1])
    np.testing.assert_array_equal(ds["added_mass_zero"].values, raw["A"][:, :, 0] * np.outer(T, T))


def test_shipx_supply_has_no_inf(data_dir: Path):
    # ShipX/VERES strip theory: 36 finite frequencies 0.1047-3.1416 rad/s and no A∞
    # (tests/data/mss/README.md); the last frequency is a real one (its damping is not zero).
    ds = cummins.read_mss(data_dir / "mss" / "supply" / "supply.mat")
    assert ds.sizes["omega"] == 36
    assert ds["omega"].values[0] == pytest.approx(0.1047198)
    assert ds["omega"].values[-1] == pytest.approx(3.141593)
    assert "added_mass_inf" not in ds and "added_mass_zero" not in ds
    assert "hydrostatic_stiffness" in ds and "inertia_matrix" in ds


def _vessel(freqs, A, B, **extra):
    v = {"freqs": np.asarray(freqs, float), "A": A, "B": B,
         "main": {"rho": 1025.0, "g": 9.81, "name": "test"}}
    v.update(extra)
    return v


def _diag_stack(nf, value=1.0):
    return np.repeat((np.eye(6) * value)[:, :, None], nf, axis=2)


def test_placeholder_needs_zero_damping(tmp_path: Path):
    # A last frequency of exactly 10 rad/s with non-zero damping is a real frequency.
    freqs = [0.5, 1.0, 10.0]
    p = tmp_path / "real10.mat"
    scipy.io.savemat(p, {"vessel": _vessel(freqs, _diag_stack(3, 2.0), _diag_stack(3, 3.0))})
    ds = cummins.read_mss(p)
    assert ds.sizes["omega"] == 3 and "added_mass_inf" not in ds
    B = _diag_stack(3, 3.0)
    B[:, :, -1] = 0.0
    A = _diag_stack(3, 2.0)
    A[:, :, -1] *= 0.5
    scipy.io.savemat(p, {"vessel": _vessel(freqs, A, B)})
    ds = cummins.read_mss(p)
    assert ds.sizes["omega"] == 2
    np.testing.assert_array_equal(ds["added_mass_inf"].values, np.eye(6))


def test_frequency_dependent_stiffness_is_left_out(tmp_path: Path):
    C = _diag_stack(3, 1.0)
    C[2, 2, 1] = 5.0
    p = tmp_path / "c.mat"
    scipy.io.savemat(p, {"vessel": _vessel([0.5, 1.0, 2.0], _diag_stack(3), _diag_stack(3), C=C)})
    with pytest.warns(HydroDataWarning, match="vessel.C varies with frequency"):
        ds = cummins.read_mss(p)
    assert "hydrostatic_stiffness" not in ds


# ---------------------------------------------------------------------------------------------
# Bad input. A .mat file has no lines: the messages name the file and the struct field (and
# the MATLAB index where one applies) in place of a line.


def _save(p: Path, content) -> None:
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        scipy.io.savemat(p, content)


def _nan_b():
    B = _diag_stack(3)
    B[1, 1, 2] = np.nan
    return B


BAD_MSS = [
    ("empty", b"", ["is empty", "MSS vessel .mat"]),
    ("text-file", b"this is not a MAT file\n" * 20, ["not a readable MATLAB v5 .mat file"]),
    ("hdf5-v7.3", b"\x89HDF\r\n\x1a\n" + bytes(200), ["MATLAB v7.3 (HDF5)", "-v7"]),
    ("no-vessel", {"ship": {"A": 1.0}}, ["no struct variable 'vessel'", "['ship']"]),
    ("no-A", {"vessel": {"freqs": np.array([1.0, 2.0]), "B": _diag_stack(2)}},
     ["vessel.A (added mass, 6x6xN) is missing"]),
    ("wrong-shape", {"vessel": _vessel([1.0, 2.0, 3.0], _diag_stack(2), _diag_stack(3))},
     ["vessel.A has shape (6, 6, 2); expected (6, 6, 3)"]),
    ("nan", {"vessel": _vessel([1.0, 2.0, 3.0], _diag_stack(3), _nan_b())},
     ["vessel.B has 1 NaN/inf values, first at MATLAB index (2, 2, 3)"]),
    ("unsorted", {"vessel": _vessel([1.0, 3.0, 2.0], _diag_stack(3), _diag_stack(3))},
     ["vessel.freqs must be >= 0, strictly ascending", "MATLAB index 3"]),
    ("text-in-freqs", {"vessel": {"freqs": "abc", "A": _diag_stack(3), "B": _diag_stack(3)}},
     ["vessel.freqs (frequencies [rad/s]) is not numeric"]),
    ("no-rho", {"vessel": {"freqs": np.array([1.0, 2.0]), "A": _diag_stack(2),
                           "B": _diag_stack(2), "main": {"name": "x"}}},
     ["pass rho=... (water density, kg/m^3) and g=... (gravity, m/s^2)"]),
]


@pytest.mark.parametrize("content, fragments", [c[1:] for c in BAD_MSS],
                         ids=[c[0] for c in BAD_MSS])
def test_bad_mss(tmp_path: Path, content, fragments):
    p = tmp_path / "bad.mat"
    _save(p, content)
    with pytest.raises(FileFormatError) as err:
        cummins.read_mss(p)
    assert err.value.path == str(p)
    assert str(err.value).startswith(f"{p}: ")
    for frag in fragments:
        assert frag in str(err.value), str(err.value)


def test_ulen_does_not_apply(data_dir: Path):
    p = data_dir / "mss" / "supply" / "supply.mat"
    with pytest.raises(FileFormatError, match="dimensional SI and have no length scale"):
        cummins.read_mss(p, ulen=2.0)
    assert cummins.read_mss(p, ulen=1.0).sizes["omega"] == 36


# ---------------------------------------------------------------------------------------------
# Forward speed (ShipX/VERES via veres2vessel: vessel.A, vessel.B are 6x6xNw xNspeed)


def _speed_file(path, data_dir, speeds=(0.0, 2.5, 5.0), *, velocities=True, c_per_speed=False):
    """A forward-speed vessel made from the semisub's zero-speed struct: the data at speed k
    are the zero-speed data times (1 + k), so each speed is recognisable."""
    import scipy.io

    vessel = scipy.io.loadmat(str(data_dir / "mss" / "semisub" / "semisub.mat"),
                              simplify_cells=True)["vessel"]
    n = len(speeds)
    out = {k: vessel[k] for k in ("freqs", "C", "MRB", "main") if k in vessel}
    out["A"] = np.stack([vessel["A"] * (1 + k) for k in range(n)], axis=3)
    out["B"] = np.stack([vessel["B"] * (1 + k) for k in range(n)], axis=3)
    if c_per_speed:  # a restoring matrix per speed too: speed k has (1 + k) x C
        out["C"] = np.stack([vessel["C"] * (1 + k) for k in range(n)], axis=3)
    if velocities:
        out["velocities"] = np.asarray(speeds, dtype=float)
    scipy.io.savemat(str(path), {"vessel": out})
    return path


def test_forward_speed_file_needs_a_speed(tmp_path, data_dir):
    p = _speed_file(tmp_path / "s.mat", data_dir)
    with pytest.raises(FileFormatError, match=r"3 forward speeds U = 0, 2\.5, 5 m/s.*speed=U"):
        cummins.read_mss(p)
    with pytest.raises(FileFormatError, match=r"no data at forward speed 1 m/s.*0, 2\.5, 5"):
        cummins.read_mss(p, speed=1.0)


@pytest.mark.filterwarnings("ignore::cummins.errors.HydroDataWarning")
def test_forward_speed_is_picked_and_recorded(tmp_path, data_dir):
    ref = cummins.read_mss(data_dir / "mss" / "semisub" / "semisub.mat")
    p = _speed_file(tmp_path / "s.mat", data_dir)
    for k, u in enumerate((0.0, 2.5, 5.0)):
        ds = cummins.read_mss(p, speed=u)
        assert ds.attrs["forward_speed"] == u
        # the synthetic speed-k data are (1 + k) x the zero-speed data, exactly
        np.testing.assert_array_equal(ds.added_mass.values, (1 + k) * ref.added_mass.values)
        np.testing.assert_array_equal(ds.radiation_damping.values,
                                      (1 + k) * ref.radiation_damping.values)
    ds = cummins.read_hydro(p, speed=5.0)
    assert ds.attrs["forward_speed"] == 5.0
    assert ref.attrs["forward_speed"] == 0.0
    # what a model file records of its data: the speed, and the option to read it again
    from cummins.io.model import source_record

    rec = source_record(ds, p, reader_options={"speed": 5.0})
    assert rec["forward_speed"] == 5.0 and rec["reader_options"] == {"speed": 5.0}


def test_forward_speed_restoring_per_speed_is_picked(tmp_path, data_dir):
    # vessel.C with a speed axis (6x6xNw xNspeed): the speed's own C is read
    ref = cummins.read_mss(data_dir / "mss" / "semisub" / "semisub.mat")
    p = _speed_file(tmp_path / "s.mat", data_dir, c_per_speed=True)
    for k, u in enumerate((0.0, 2.5, 5.0)):
        ds = cummins.read_mss(p, speed=u)
        np.testing.assert_array_equal(ds["hydrostatic_stiffness"].values,
                                      ref["hydrostatic_stiffness"].values * (1 + k))


def test_forward_speed_file_without_velocities_is_refused(tmp_path, data_dir):
    p = _speed_file(tmp_path / "s.mat", data_dir, velocities=False)
    with pytest.raises(FileFormatError, match="no vessel.velocities"):
        cummins.read_mss(p, speed=0.0)


def test_speed_for_a_zero_speed_format_is_refused(data_dir):
    with pytest.raises(FileFormatError, match="zero-speed data only"):
        cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1", speed=2.0)


def test_cli_speed_option(tmp_path, data_dir, capsys):
    from cummins.cli import main

    p = _speed_file(tmp_path / "s.mat", data_dir)
    assert main(["inspect", str(p)]) == 3
    assert "--speed U" in capsys.readouterr().err
    assert main(["-q", "inspect", str(p), "--speed", "2.5"]) == 0
    assert main(["-q", "inspect", str(p), "--speed", "1"]) == 3
    assert "no data at forward speed 1 m/s" in capsys.readouterr().err
