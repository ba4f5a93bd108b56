"""OpenFAST HydroDyn .ss export, checked against the rules of HydroDyn's SS_Rad_Init."""

from __future__ import annotations

import numpy as np
import pytest
from known_fits import assemble, known_coupling, known_fit, real_fit, transfer

from cummins.errors import CumminsWarning, FileFormatError, ModelError
from cummins.io.hydrodyn import abm4_max_step, read_hydrodyn_ss, write_hydrodyn_ss
from cummins.models import RadiationFit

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


def test_dof_subset_is_zero_rows_with_flags_one(fit, tmp_path):
    # OpenFAST enables every DOF and aborts on a flag 0 (client README): a subset is written
    # as zero B columns / C rows with no states, every flag 1, and with no warning.
    model = assemble(fit)
    path = write_hydrodyn_ss(model, tmp_path / "s.ss", dofs=["Surge", "Heave", "Pitch"])
    path2 = write_hydrodyn_ss(model, tmp_path / "t.ss", dofs=[1, 0, 1, 0, 1, 0])
    assert path.read_text().splitlines()[1:] == path2.read_text().splitlines()[1:]
    assert path.read_text().splitlines()[1].split()[:6] == ["1"] * 6
    back = read_hydrodyn_ss(path)
    assert back.info["enabled"] == [True] * 6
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
    # DOFs the model does not have: flag 1, no states, zero B column and C row
    assert lines[1].split()[:12] == ["1"] * 12
    assert lines[3].split()[:12] == ["0", "0", "8", "0", "0", "0"] * 2  # K11+K21, K12+K22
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

    # A short row: list-directed input takes the missing value from the next line, every
    # later row shifts, and the file runs out of values (HydroDyn: read error).
    short = lines.copy()
    short[7] = " ".join(short[7].split()[:-1])
    bad.write_text("\n".join(short) + "\n")
    with pytest.raises(FileFormatError, match="the file ends while reading row") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == len(lines)

    wrong = lines.copy()
    wrong[3] = "1 " + wrong[3]
    bad.write_text("\n".join(wrong) + "\n")
    with pytest.raises(FileFormatError, match="sum to") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 4

    for flag in ("2", "0"):  # 0: OpenFAST enables every DOF and aborts on a flag 0
        bad_flag = lines.copy()
        bad_flag[1] = flag + bad_flag[1][1:]
        bad.write_text("\n".join(bad_flag) + "\n")
        with pytest.raises(FileFormatError, match="flags must all be 1") as e:
            read_hydrodyn_ss(bad)
        assert e.value.line == 2

    for junk in ("x", "1.0e", "1..0"):
        nan = lines.copy()
        nan[4] = junk + " " + nan[4]
        bad.write_text("\n".join(nan) + "\n")
        with pytest.raises(FileFormatError, match="not a number") as e:
            read_hydrodyn_ss(bad)
        assert e.value.line == 5

    big = lines.copy()
    big[4] = "1.0+999 " + big[4]
    bad.write_text("\n".join(big) + "\n")
    with pytest.raises(FileFormatError, match="overflows") as e:
        read_hydrodyn_ss(bad)
    assert e.value.line == 5


def test_reader_reads_what_hydrodyn_reads(fit, tmp_path):
    # Fortran list-directed input (HydroDyn's ReadAry): CRLF, D exponents, commas, an
    # exponent without its letter, repeat counts, an extra value at the end of a row, '/'
    # ending a row early (the rest 0), and a row wrapped onto two lines.
    text = _good_file(fit, tmp_path)
    ref = read_hydrodyn_ss(tmp_path / "g.ss")
    lines = text.splitlines()
    N = ref.n_states
    lines[4] = lines[4].replace("e", "D").replace(" ", ", ")
    row = ref.A[1].copy()
    row[0] = 1.0e5
    lines[5] = " ".join(["1.0+05"] + [repr(float(v)) for v in row[1:]]) + " 7.0 extra text"
    lines[6] = f"{N}*0.0"
    lines[7] = "0.0 /"
    # B row 1 wrapped onto two lines (one record more in HydroDyn's count)
    b1 = lines[4 + N].split()
    lines[4 + N : 5 + N] = [" ".join(b1[:2]), " ".join(b1[2:])]
    p = tmp_path / "f.ss"
    p.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    with pytest.warns(CumminsWarning, match="Severe"):
        got = read_hydrodyn_ss(p)
    expect = ref.A.copy()
    expect[1] = row
    expect[2] = 0.0
    expect[3] = 0.0
    assert np.array_equal(got.A, expect)
    assert np.array_equal(got.B, ref.B) and np.array_equal(got.C, ref.C)


def test_reader_warns_on_trailing_blank_line(fit, tmp_path):
    # HydroDyn counts a blank last line as a record and prints a Severe message, then reads
    # the same values (client README): a warning, and the same matrices.
    text = _good_file(fit, tmp_path)
    p = tmp_path / "blank.ss"
    p.write_text(text + "\n")
    with pytest.warns(CumminsWarning, match="Severe"):
        got = read_hydrodyn_ss(p)
    assert np.array_equal(got.A, read_hydrodyn_ss(tmp_path / "g.ss").A)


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


# ----------------------------------------------------------------------------- HydroDyn's step


def _hydrodyn_abm4(lam: complex, h: float, steps: int) -> np.ndarray:
    """|x_n| of HydroDyn's SS_Rad_ABM4 on ẋ = λx, x0 = 1, written from its update formulas.

    Steps 0..2 are RK4 (SS_Rad_AB4 falls back to RK4 for n <= 2 and ABM4 keeps the
    predictor then); later steps predict with AB4 and correct with AM4 (9, 19, −5, 1)/24, the
    derivative history holding f at the corrected states.
    """
    f = lambda x: lam * x  # noqa: E731
    x = 1.0 + 0j
    hist = []  # f(x_n), f(x_n-1), ...
    out = np.empty(steps)
    for n in range(steps):
        hist.insert(0, f(x))
        del hist[4:]
        if n <= 2:
            k1 = f(x)
            k2 = f(x + h / 2 * k1)
            k3 = f(x + h / 2 * k2)
            k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            xp = x + h / 24 * (55 * hist[0] - 59 * hist[1] + 37 * hist[2] - 9 * hist[3])
            x = x + h / 24 * (9 * f(xp) + 19 * hist[0] - 5 * hist[1] + hist[2])
        out[n] = abs(x)
    return out


@pytest.mark.parametrize("zeta", [1.0, 0.5, 0.1, 0.004])
def test_abm4_max_step_is_hydrodyn_stability_limit(zeta):
    # The bound from the characteristic polynomial against HydroDyn's recurrence itself:
    # 1 % below h* the state decays, 1 % above it grows (zeta = 0.004 is the case where the
    # ray leaves and re-enters the region, found by the grid scan).
    w0 = 3.0
    lam = w0 * complex(-zeta, np.sqrt(max(1 - zeta**2, 0.0)))
    h = float(abm4_max_step(lam))
    assert h > 0
    below = _hydrodyn_abm4(lam, 0.99 * h, 40000)
    above = _hydrodyn_abm4(lam, 1.01 * h, 40000)
    assert below[-1] < below[:100].max() and np.all(np.isfinite(below))
    assert above[-1] > 2 * above[:100].max()  # grows (slowly: 1 % past the bound)
    if zeta == 1.0:
        # real axis: |λ| h* = 1.285 (the interval (-1.28, 0) of ABM4 in PECE mode)
        assert abs(h * w0 - 1.285) < 2e-3


def test_abm4_max_step_edge_cases():
    h = abm4_max_step(np.array([[-1.0, 0.0], [1.0 + 1j, -2.0]]))
    assert h.shape == (2, 2)
    assert h[0, 1] == 0.0 and h[1, 0] == 0.0  # not in the open left half-plane
    assert h[1, 1] == pytest.approx(h[0, 0] / 2, rel=1e-9)  # h* scales as 1/|λ|


def _fast_fit(w_fast):
    """Heave–Heave K̂ with a slow mode and a critically damped mode at w_fast rad/s."""
    c = known_coupling("Heave", "Heave", [(1e5, 0.6, 0.4), (2e3, w_fast, 1.0)])
    return RadiationFit(couplings={("Heave", "Heave"): c}, dofs=("Heave",),
                        added_mass_inf=np.eye(1), symmetric=True)


def test_writer_refuses_a_pole_hydrodyn_cannot_integrate(tmp_path):
    # The IEA semi's export that HydroDyn turned into NaN had a pole at -7.6e5 rad/s.
    fit = _fast_fit(7.6e5)
    out = tmp_path / "fast.ss"
    with pytest.raises(ModelError, match=r"RdtnDT = 0\.05 s") as e:
        write_hydrodyn_ss(fit, out)  # the default step is checked without being asked
    msg = str(e.value)
    h_safe = float(abm4_max_step(-7.6e5))
    assert "K_Heave,Heave" in msg and "-7.6e+05" in msg
    assert f"largest safe step is {h_safe:.3g} s" in msg.replace("1.69e-06", f"{h_safe:.3g}")
    assert not out.exists() and list(tmp_path.iterdir()) == []
    # at the step the message names, it is written and reads back
    safe = float(msg.split("largest safe step is ")[1].split(" s")[0])
    assert 0.99 * h_safe <= safe <= h_safe
    write_hydrodyn_ss(fit, out, dt=safe)
    assert "RdtnDT <= " in out.read_text().splitlines()[0]
    with pytest.raises(ModelError, match="positive"):
        write_hydrodyn_ss(fit, tmp_path / "x.ss", dt=0.0)


def test_real_fit_passes_the_default_step(fit, tmp_path):
    # the bundled semisub's default fit is integrable at RdtnDT = 0.05 s, with margin
    poles = np.linalg.eigvals(assemble(fit).A)
    assert abm4_max_step(poles).min() > 0.1
    write_hydrodyn_ss(fit, tmp_path / "s.ss")
    # ... and refused at a step beyond its fastest pole's limit
    with pytest.raises(ModelError, match="largest safe step"):
        write_hydrodyn_ss(fit, tmp_path / "t.ss", dt=1.0)


def test_cli_export_checks_the_step(tmp_path):
    import contextlib
    import io

    from cummins import write_model
    from cummins.cli import main

    def run(argv):
        o, e = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
            code = main([str(a) for a in argv])
        return code, o.getvalue(), e.getvalue()

    write_model(_fast_fit(7.6e5), tmp_path / "fast.nc")
    out = tmp_path / "fast.ss"
    code, _, err = run(["export", tmp_path / "fast.nc", "--to", "hydrodyn", "-o", out])
    assert code != 0 and "K_Heave,Heave" in err and "largest safe step" in err
    assert "Traceback" not in err and not out.exists()
    code, _, err = run(["export", tmp_path / "fast.nc", "--to", "hydrodyn", "-o", out,
                        "--dt", "1e-6"])
    assert code == 0, err
    assert read_hydrodyn_ss(out).n_states == 4


# ----------------------------------------------------------------------------- ABM4 accuracy


def _abm4_recurrence(A, B, C, w, dt, held):
    """HydroDyn's ABM4 PECE stepped by hand on q̇ = e^{jωt} from the exact steady state: the
    response C x_n / q̇_n at the end (an independent check of the closed form)."""
    from cummins.io.hydrodyn import _AB4, _AM4

    n = int(400.0 / dt)  # the start-up transient (slowest pole −0.1/s) decays by e^-40
    t = np.arange(n) * dt
    u = np.exp(1j * w * t)
    X = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B[:, 0])
    x = [X * u[k] for k in range(4)]
    f = [A @ x[k] + B[:, 0] * u[k] for k in range(4)]
    for k in range(3, n - 1):
        hist = [f[k - j] for j in range(4)]
        xp = x[k] + dt * sum(_AB4[j] * hist[j] for j in range(4))
        fp = A @ xp + B[:, 0] * (u[k] if held else u[k + 1])
        x.append(x[k] + dt * (_AM4[0] * fp + _AM4[1] * hist[0] + _AM4[2] * hist[1]
                              + _AM4[3] * hist[2]))
        f.append(A @ x[k + 1] + B[:, 0] * u[k + 1])
    return (C @ x[-1])[0] / u[-1]


@pytest.mark.parametrize("input_", ["held", "exact"])
def test_abm4_frequency_response_is_the_recurrence(input_):
    from cummins.io.hydrodyn import abm4_frequency_response

    A = np.array([[-0.1, 2.0, 0.0], [-2.0, -0.1, 0.0], [0.0, 0.0, -3.0]])
    B = np.array([[1.0], [0.5], [1.0]])
    C = np.array([[0.3, -1.0, 2.0]])
    for w, dt in ((1.3, 0.2), (2.1, 0.05)):
        got = abm4_frequency_response(A, B, C, [w], dt, input=input_)[0, 0, 0]
        ref = _abm4_recurrence(A, B, C, w, dt, held=input_ == "held")
        assert abs(got - ref) <= 1e-9 * abs(ref)  # a linear recurrence: exact to rounding


def test_abm4_error_order_in_dt():
    # held input: first order (halving dt halves the error); exact input: fourth order
    from cummins.io.hydrodyn import abm4_frequency_response

    A = np.array([[-0.2, 1.5], [-1.5, -0.2]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[0.0, 1.0]])
    w = np.array([1.4])
    exact = (C @ np.linalg.solve(1j * w[0] * np.eye(2) - A, B))[0, 0]
    for mode, order in (("held", 1), ("exact", 4)):
        e1, e2 = (abs(abm4_frequency_response(A, B, C, w, h, input=mode)[0, 0, 0] - exact)
                  for h in (0.02, 0.01))
        assert e1 / e2 == pytest.approx(2**order, rel=0.1)


def test_export_reports_the_integration_error_and_warns_past_five_percent(tmp_path):
    # one heave coupling with a lightly damped pair at 2.8 rad/s, near the top of its fitted
    # band (0.05-3 rad/s): at 0.05 s the held-input error is a lag of about 3/8 dt, i.e.
    # ω·3/8·dt ≈ 5 % in phase, more near the resonance
    base = known_fit(DOFS, [("Heave", "Heave")], np.ones(6), seed=1)
    c = known_coupling("Heave", "Heave", [(1.0, 2.8, 0.05)])
    fit = RadiationFit(couplings={("Heave", "Heave"): c}, dofs=base.dofs,
                       added_mass_inf=base.added_mass_inf)
    with pytest.warns(CumminsWarning, match=r"RdtnDT <= [0-9.]+ s keeps that under 5 %"):
        p = write_hydrodyn_ss(fit, tmp_path / "fast.ss", dt=0.05)
    assert "integration error there" in p.read_text().splitlines()[0]
    import warnings as _w

    with _w.catch_warnings():
        _w.simplefilter("error", CumminsWarning)
        write_hydrodyn_ss(fit, tmp_path / "fine.ss", dt=0.002)
