"""OpenFAST HydroDyn .ss export, checked against the rules of HydroDyn's SS_Rad_Init."""

from __future__ import annotations

import numpy as np
import pytest

from cummins.errors import CumminsWarning, FileFormatError, ModelError
from cummins.io.hydrodyn import read_hydrodyn_ss, write_hydrodyn_ss

from . import assemble, known_fit, read_quietly, real_fit, transfer

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
W = np.logspace(-2, 2, 200)


@pytest.fixture(scope="module")
def fit(data_dir):
    """The paper's semisub (WAMIT), fitted by cummins: couplings 11,15,22,24,33,44,55,66."""
    return real_fit(data_dir / "mss" / "semisub" / "semisub.1")


def _file_matrices(path):
    lines = path.read_text().splitlines()
    N = int(lines[2].split()[0])
    rows = [np.array(line.split(), dtype=float) for line in lines[4:]]
    return np.array(rows[:N]), np.array(rows[N : 2 * N]), np.array(rows[2 * N :])


def _rel_err(K, Khat):
    """Worst error per coupling relative to that coupling's peak |K̂| (zero couplings: absolute)."""
    peak = np.abs(K).max(axis=0)
    err = np.abs(K - Khat).max(axis=0)
    return np.where(peak > 0, err / np.where(peak > 0, peak, 1.0), err)


def test_round_trip_transfer_matrix_and_sign(fit, tmp_path):
    model = assemble(fit)
    path = write_hydrodyn_ss(model, tmp_path / "semisub.ss")
    back = read_hydrodyn_ss(path)
    K = model.frequency_response(W)
    # 17 significant digits are written, so only the evaluation's round-off remains.
    assert _rel_err(K, back.frequency_response(W)).max() < 1e-10
    # and each coupling's own SISO fit (the MIMO assembly is exact too)
    assert _rel_err(transfer(fit, W), back.frequency_response(W)).max() < 1e-10
    # Sign: HydroDyn adds C x to the loads, so the file's C (sI - A)^-1 B is the radiation
    # force per velocity, -K̂; its diagonal real part (the damping) must be negative.
    A, B, C = _file_matrices(path)
    H = np.stack([C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) for w in W])
    assert _rel_err(-K, H).max() < 1e-10
    assert np.all(np.real(np.diagonal(H, axis1=1, axis2=2)) < 0)


def test_layout_follows_ss_rad_init(fit, tmp_path):
    path = write_hydrodyn_ss(assemble(fit), tmp_path / "s.ss")
    lines = path.read_text().splitlines()
    N = int(lines[2].split()[0])
    assert lines[1].split()[:6] == ["1"] * 6
    per_dof = [int(t) for t in lines[3].split()[:6]]
    # Block of DOF j = every coupling driven by velocity j (K̂_ij for all i).
    expect = [sum(fit.get(i, j).order for i in DOFS if fit.get(i, j) is not None) for j in DOFS]
    assert per_dof == expect and sum(per_dof) == N
    assert len(lines) == 4 + 2 * N + 6  # HydroDyn: (Nlines - 6 NBody)/2 == N
    A, B, C = _file_matrices(path)
    assert A.shape == (N, N) and B.shape == (N, 6) and C.shape == (6, N)
    # Contiguous blocks: states of block j are driven only by velocity j and A has no
    # coupling between blocks.
    edges = np.cumsum([0, *per_dof])
    for j in range(6):
        blk = slice(edges[j], edges[j + 1])
        assert np.all(B[blk][:, np.arange(6) != j] == 0)
        outside = np.ones(N, bool)
        outside[blk] = False
        assert np.all(A[blk][:, outside] == 0)


def test_disabled_dofs_drop_whole_blocks(fit, tmp_path):
    model = assemble(fit)
    with pytest.warns(CumminsWarning, match="flagged 0"):
        path = write_hydrodyn_ss(model, tmp_path / "s.ss", dofs=["Surge", "Heave", "Pitch"])
    with pytest.warns(CumminsWarning):
        path2 = write_hydrodyn_ss(model, tmp_path / "t.ss", dofs=[1, 0, 1, 0, 1, 0])
    assert path.read_text().splitlines()[1:] == path2.read_text().splitlines()[1:]
    back = read_hydrodyn_ss(path)
    assert back.info["enabled"] == [True, False, True, False, True, False]
    full = write_hydrodyn_ss(model, tmp_path / "full.ss")
    per_full = read_hydrodyn_ss(full).info["states_per_dof"]
    per = back.info["states_per_dof"]
    # Whole blocks: kept DOFs keep exactly their full block, dropped DOFs have none.
    assert per == [per_full[k] if k in (0, 2, 4) else 0 for k in range(6)]
    keep = [0, 2, 4]
    H = back.frequency_response(W)
    K = transfer(fit, W)
    assert _rel_err(K[:, keep][:, :, keep], H[:, keep][:, :, keep]).max() < 1e-10
    drop = [1, 3, 5]
    assert np.all(H[:, drop, :] == 0) and np.all(H[:, :, drop] == 0)


def test_multibody_and_missing_dofs(tmp_path):
    dofs = ["cyl1__Heave", "cyl2__Heave"]
    fit = known_fit(dofs, [(dofs[0], dofs[0]), (dofs[0], dofs[1]), (dofs[1], dofs[1])],
                    np.array([1e5, 1e5]), seed=3)
    path = write_hydrodyn_ss(assemble(fit), tmp_path / "two.ss")
    lines = path.read_text().splitlines()
    assert lines[1].split()[:12] == ["0", "0", "1", "0", "0", "0"] * 2
    back = read_hydrodyn_ss(path)
    assert back.dofs[2] == "body1__Heave" and back.dofs[8] == "body2__Heave"
    H = back.frequency_response(W)[:, [2, 8]][:, :, [2, 8]]
    assert _rel_err(transfer(fit, W), H).max() < 1e-10


def _good_file(fit, tmp_path):
    return write_hydrodyn_ss(assemble(fit), tmp_path / "g.ss").read_text()


def test_reader_rejects_what_hydrodyn_rejects(fit, tmp_path):
    text = _good_file(fit, tmp_path)
    lines = text.splitlines()
    bad = tmp_path / "bad.ss"

    bad.write_text(text + "\n")  # a blank last line is a record to HydroDyn
    with pytest.raises(FileFormatError, match=r"expected \d+ = 4 \+ 2") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == len(lines) + 1

    short = lines.copy()
    short[7] = " ".join(short[7].split()[:-1])
    bad.write_text("\n".join(short) + "\n")
    with pytest.raises(FileFormatError, match="row 4 of A has .* expected") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 8

    wrong = lines.copy()
    wrong[3] = "1 " + wrong[3]
    bad.write_text("\n".join(wrong) + "\n")
    with pytest.raises(FileFormatError, match="sum to") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 4

    flag = lines.copy()
    flag[1] = "2" + flag[1][1:]
    bad.write_text("\n".join(flag) + "\n")
    with pytest.raises(FileFormatError, match="0 or 1") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 2

    nan = lines.copy()
    nan[4] = "x" + nan[4][1:]
    bad.write_text("\n".join(nan) + "\n")
    with pytest.raises(FileFormatError, match="not a number") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 5


def test_reader_accepts_fortran_conventions(fit, tmp_path):
    # SS_Fitting writes CRLF, D exponents are legal Fortran input, commas separate values.
    text = _good_file(fit, tmp_path)
    lines = text.splitlines()
    lines[4] = lines[4].replace("e", "D").replace(" ", ", ")
    p = tmp_path / "f.ss"
    p.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    ref = tmp_path / "g.ss"
    assert np.array_equal(read_hydrodyn_ss(p).A, read_hydrodyn_ss(ref).A)


def test_never_overwrites_and_leaves_nothing_on_failure(fit, tmp_path):
    path = tmp_path / "s.ss"
    path.write_text("keep me")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        write_hydrodyn_ss(assemble(fit), path)
    assert path.read_text() == "keep me"
    write_hydrodyn_ss(assemble(fit), path, overwrite=True)
    assert path.read_text() != "keep me"
    bad = known_fit(["Heave", "Flex1"], [("Heave", "Heave"), ("Flex1", "Flex1")], np.ones(2))
    with pytest.raises(ModelError, match="not a rigid-body DOF"):
        write_hydrodyn_ss(assemble(bad), tmp_path / "x.ss")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.ss"]
