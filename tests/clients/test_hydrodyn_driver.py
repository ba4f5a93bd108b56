"""cummins' .ss exports run in OpenFAST's HydroDyn driver with prescribed in-band motion.

For each vessel three runs share one deck and one motion: RdtnMod = 0 (no memory force),
1 (HydroDyn's own convolution of K(t) from the .1) and 2 (the cummins .ss). The memory force
of run m is B1Rdt*(m) − B1Rdt*(0). It is compared with the steady state computed from the
BEM data's own K(jω) at the excitation frequencies (tests/clients/steady.py) over the last
150 s of 300 s, after a 20 s ramp; the transients of every model have decayed by then.

Tolerance: 5 % RMS per DOF. The driver's explicit ABM4 integration alone differs from an exact
simulation of the same matrices by 2–4 % RMS at RdtnDT = 0.05 s (measured on this driver, its
README); the fits add < 1.1 % (measured here, fit against data, same motion). The cummins
file must also be no worse than HydroDyn's own convolution on the same run.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import cummins
from cummins.errors import CumminsWarning, HydroDataWarning, ModelError
from cummins.io.hydrodyn import abm4_max_step, write_hydrodyn_ss
from cummins.models import CouplingFit, RadiationFit
from cummins.realize import realize

from .hydrodyn_deck import (
    Platform,
    driver_problem,
    rdt_channels,
    run_driver,
    write_deck,
    write_motion,
)
from .steady import data_kernel, in_band_sine, rigid_transfer, rms_error

DATA = Path(__file__).resolve().parents[1] / "data"
IEA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "iea15_umainesemi"
RDTN_DT = 0.05  # the step write_hydrodyn_ss checks by default
T_END, WINDOW, RAMP = 300.0, 150.0, 20.0
TOL = 0.05  # see the module docstring


@pytest.fixture(scope="module")
def driver():
    why = driver_problem()
    if why:
        pytest.skip(why)


def _read(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)  # data facts, documented in READMEs
        return cummins.read_hydro(path, **kw)


def _fit(ds):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return cummins.fit_radiation(ds)


def run_case(folder: Path, ds, plat_files, volume, ss, *, band, dt=RDTN_DT, n_bodies=1,
             ref=((0.0, 0.0, 0.0),), mods=(0, 1, 2), amp_t=1.0, amp_r=0.01, kernel=None):
    """Run the deck for each RdtnMod; memory-force RMS error per DOF of each against the data.

    ``plat_files`` and ``ss`` are lists (one per body) for NBodyMod = 3; ``kernel`` maps the
    data's K(jω) onto what the deck models (default: all of it).
    """
    files = ([{**f, "ss": s} for f, s in zip(plat_files, ss, strict=True)]
             if isinstance(plat_files, list) else {**plat_files, "ss": ss})
    plat = Platform(files=files, rho=float(ds.attrs["rho"]),
                    g=float(ds.attrs["g"]), depth=float(ds.attrs.get("water_depth", np.inf)),
                    volume=volume, ref=ref)
    ms = in_band_sine(ds, band, 8, amp_t, amp_r, ramp=RAMP)  # PRP motion, 6 DOFs
    n = int(round(T_END / dt))
    t = np.arange(n + 1) * dt
    q, qd, qdd = ms.motion(t)
    runs = {}
    for mod in mods:
        d = folder / f"rdtnmod{mod}"
        inp = write_deck(d, plat, rdtn_mod=mod, rdtn_dt=dt, dt=dt, n_steps=n)
        write_motion(d, t, q, qd, qdd)
        runs[mod] = run_driver(inp)
    problems = {m: r.problems() for m, r in runs.items()}
    for m, r in runs.items():
        if m == 2 and n_bodies > 1 and "insufficient LinNames" in r.stdout:
            # Measured on this driver: any .ss with NBody > 1 (even 12 states of A = −I)
            # stops HydroDyn's initialisation, RdtnMod = 0 and 1 run.
            assert not problems[0] and not problems[1], problems
            pytest.xfail("this HydroDyn driver stops at initialisation for every coupled .ss "
                         "with NBody > 1, NBodyMod = 1 ('MV_InitVarsJac: insufficient LinNames "
                         "given for WAMIT(1)%SS_Rdtn'), a client limitation; one 6-DOF .ss "
                         "per body with NBodyMod = 3 runs (next test)")
    channels = rdt_channels(n_bodies)
    F = {m: np.column_stack([r.column(c) for c in channels]) for m, r in runs.items()
         if not problems[m]}
    errors = {}
    if 0 in F:
        tt = runs[0].column("Time")
        win = tt >= T_END - WINDOW
        K = data_kernel(ds, ms.omega)
        if kernel is not None:
            K = kernel(K)
        ref_force = ms.memory_force(K, tt, rigid_transfer(ref))[win]
        for m in F:
            if m:
                errors[m] = rms_error((F[m] - F[0])[win], ref_force)
    return problems, errors


def _assert_good(problems, errors, dofs):
    for m, p in problems.items():
        assert not p, f"RdtnMod = {m}: {p}"
    e2, e1 = errors[2], errors[1]
    report = ", ".join(f"{d} {100 * a:.2f}% (conv. {100 * b:.2f}%)"
                       for d, a, b in zip(dofs, e2, e1, strict=True))
    assert np.all(e2 <= TOL), report
    assert np.all(e2 <= e1), report


# ----------------------------------------------------------------------------- single bodies


@pytest.fixture(scope="module")
def semisub():
    src = DATA / "mss" / "semisub"
    ds = _read(src / "semisub.1")
    files = {e: src / f"semisub.{e}" for e in ("1", "3", "hst")}
    return ds, _fit(ds), files


def test_semisub_memory_force_in_hydrodyn(driver, semisub, tmp_path):
    ds, fit, files = semisub
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss")  # checked at RdtnDT = 0.05 s
    # WAMIT .out: displaced volume 50 713.9 m³
    problems, errors = run_case(tmp_path, ds, files, [50713.9], ss, band=(0.2, 1.3))
    _assert_good(problems, errors, fit.dofs)


@pytest.mark.slow  # a joint-A∞ fit (~15 CPU-s) and three driver runs
def test_data_without_added_mass_limits_run_in_hydrodyn(driver, semisub, tmp_path):
    # BEM data with neither A(0) nor A∞ (Capytaine, HAMS, Nemoh give none): HydroDyn refuses
    # a .1 without both limits, so the .1 written by cummins carries the fit's joint A∞ and the
    # model's A(0) = A∞ + dK̂/ds(0). The memory force is then the model of
    # K(jω) = B + jω(A − Â∞) with the identified Â∞, which is the reference here.
    full, _, _ = semisub
    ds = full.drop_vars(["added_mass_inf", "added_mass_zero"])
    fit = _fit(ds)
    (tmp_path / "wamit").mkdir()
    files = cummins.write_wamit(ds, tmp_path / "wamit" / "plat", model=fit)
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss")
    ref = ds.assign(added_mass_inf=(("influenced_dof", "radiating_dof"), fit.added_mass_inf))
    problems, errors = run_case(tmp_path, ref, files, [50713.9], ss, band=(0.2, 1.3),
                                mods=(0, 2))
    for m, p in problems.items():
        assert not p, f"RdtnMod = {m}: {p}"
    report = ", ".join(f"{d} {100 * e:.2f}%" for d, e in zip(fit.dofs, errors[2], strict=True))
    print("no limits in the data, .1 from write_wamit: memory-force RMS error", report)
    assert np.all(errors[2] <= TOL), report


def test_hydrodyn_integration_error_is_the_predicted_one(driver, semisub, tmp_path):
    # The export's accuracy figure (abm4_frequency_response, input held over each step) is
    # what HydroDyn does: its memory force follows the predicted response of the same matrices
    # far more closely than it follows the exact (continuous) model. Run at RdtnDT = 0.1 s so
    # that the integration effect (a lag of ~3/8 dt, first order) stands well above the rest.
    from cummins.io.hydrodyn import abm4_frequency_response
    from cummins.realize import as_radiation_model

    from .steady import in_band_sine

    ds, fit, files = semisub
    dt, band = 0.1, (0.2, 1.3)
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss", dt=dt)
    rad = as_radiation_model(fit)
    w = in_band_sine(ds, band, 8, 1.0, 0.01, ramp=RAMP).omega  # run_case's motion
    held = abm4_frequency_response(rad.A, rad.B, rad.C, w, dt)
    exact = rad.frequency_response(w)
    _, to_pred = run_case(tmp_path / "p", ds, files, [50713.9], ss, band=band, dt=dt,
                          mods=(0, 2), kernel=lambda K: held)
    _, to_exact = run_case(tmp_path / "e", ds, files, [50713.9], ss, band=band, dt=dt,
                           mods=(0, 2), kernel=lambda K: exact)
    report = ", ".join(f"{d} {100 * a:.2f}% vs {100 * b:.2f}%"
                       for d, a, b in zip(fit.dofs, to_pred[2], to_exact[2], strict=True))
    print("HydroDyn memory force vs predicted (held input) vs exact model:", report)
    # The prediction accounts for most of the difference from the exact model on every DOF
    # (measured here: heave 0.00 % left of 3.64 %, surge 0.23 % of 3.45 %, yaw 1.15 % of
    # 3.71 %; what remains is the driver's start-up and motion interpolation): at least 60 %.
    assert np.all(to_pred[2] <= 0.4 * to_exact[2]), report


def test_barge_memory_force_in_hydrodyn(driver, tmp_path):
    ds = _read(DATA / "capytaine" / "barge_6dof_deep.nc")
    fit = _fit(ds)
    src = DATA / "wamit_from_capytaine"  # the same Capytaine case in WAMIT format
    files = {"1": src / "barge.1", "3": src / "barge.3", "hst": src / "barge.hst"}
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss")
    problems, errors = run_case(tmp_path, ds, files, [80 * 20 * 5.0], ss, band=(0.2, 1.3))
    _assert_good(problems, errors, fit.dofs)


def test_dof_subset_runs_in_hydrodyn(driver, semisub, tmp_path):
    # A subset used to be flagged 0, which made the driver write past an array and abort.
    ds, fit, files = semisub
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss", dofs=["Surge", "Heave", "Pitch"])
    problems, _ = run_case(tmp_path, ds, files, [50713.9], ss, band=(0.2, 1.3), mods=(0, 2))
    assert not problems[0] and not problems[2], problems


# ----------------------------------------------------------------------------- the step check


def _fast_heave_fit(w_fast):
    """Heave K̂(s) = r₁s/(s² + 2ζ₁ω₁s + ω₁²) + r₂s/(s + w_fast)², a known passive model."""
    d1 = np.array([1.0, 2 * 0.4 * 0.6, 0.6**2])
    d2 = np.array([1.0, 2 * w_fast, w_fast**2])
    num = np.trim_zeros(np.polyadd(np.polymul([2e5, 0.0], d2), np.polymul([2e3, 0.0], d1)), "f")
    den = np.polymul(d1, d2)
    A, B, C, D = realize(num, den)
    c = CouplingFit(influenced_dof="Heave", radiating_dof="Heave", order=4, num=num, den=den,
                    A=A, B=B, C=C, D=D, stable=True, passive=True, metrics={},
                    band=(0.05, 3.0), omega=np.linspace(0.05, 3.0, 10))
    return RadiationFit(couplings={("Heave", "Heave"): c}, dofs=("Heave",),
                        added_mass_inf=np.eye(1), symmetric=True)


def test_step_check_agrees_with_hydrodyn(driver, semisub, tmp_path):
    # A critically damped pole pair at -40 rad/s: ABM4's real-axis bound 1.285/40 = 0.032 s.
    # The writer refuses it at 0.05 s and accepts it at 0.025 s; HydroDyn's driver, run on the
    # same file, gives NaN at 0.05 s (exit code 0) and finite output at 0.025 s.
    ds, _, files = semisub
    fit = _fast_heave_fit(40.0)
    h = float(abm4_max_step(-40.0))
    assert 0.025 < h < 0.05
    with pytest.raises(ModelError, match="largest safe step is 0.0321 s"):
        write_hydrodyn_ss(fit, tmp_path / "refused.ss")
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss", dt=0.025)
    bad, _ = run_case(tmp_path / "a", ds, files, [50713.9], ss, band=(0.2, 1.3), mods=(2,))
    good, _ = run_case(tmp_path / "b", ds, files, [50713.9], ss, band=(0.2, 1.3), mods=(2,),
                       dt=0.025)
    assert any("non-finite" in p for p in bad[2]), bad
    assert not good[2], good


# ----------------------------------------------------------------------------- IEA 15 MW semi


@pytest.fixture(scope="module")
def iea():
    if not IEA.is_dir():
        pytest.skip(f"IEA 15 MW semi data not found at {IEA}")
    root = IEA / "IEA-15-240-RWT-UMaineSemi"
    # WAMIT report (.out under another name): g = 9.80665, rho = 1025, ULEN = 1, 200 m deep,
    # displaced volume 20 132 m³ (data README)
    ds = _read(root.with_suffix(".1"), rho=1025.0, g=9.80665, ulen=1.0)
    files = {"1": root.with_suffix(".1"), "3": root.with_suffix(".3"),
             "hst": root.with_suffix(".hst")}
    return ds, _fit(ds), files


def test_iea_default_fit_is_integrable_at_the_default_step(iea):
    # HydroDyn gave NaN within 2 s for the default export (issue 14): a pole at -7.6e5 rad/s,
    # then poles with zeta ~ 7e-6 at the irregular frequencies 3.97 and 4.35 rad/s. The default
    # fit now has every pole within ABM4's stability region at RdtnDT = 0.05 s, so the writer
    # takes it without being told a step.
    _, fit, _ = iea
    poles = np.linalg.eigvals(cummins.radiation_model(fit).A)
    assert abm4_max_step(poles).min() >= RDTN_DT


def test_iea_memory_force_in_hydrodyn(driver, iea, tmp_path):
    ds, fit, files = iea
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss")
    problems, errors = run_case(tmp_path, ds, files, [20132.0], ss, band=(0.2, 1.3))
    _assert_good(problems, errors, fit.dofs)


@pytest.mark.slow  # a fit at order cap 30 (~40 s) and three driver runs
def test_iea_high_order_fit_in_hydrodyn(driver, iea, tmp_path):
    # A user after more accuracy raises the order cap: at 30 the IEA semi's surge and sway
    # take 29-30 (215 states) and the assembled realisation is far from orthogonal (cond of
    # its eigenvectors ~6e8 measured, against 2.7e6 at the default cap). HydroDyn integrates
    # the .ss explicitly (ABM4 at RdtnDT): the export must still run and agree with the data.
    ds, _, files = iea
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        fit = cummins.fit_radiation(ds, max_order=30)
    assert max(cf.order for cf in fit.couplings.values()) > 20  # the cap was used
    ss = write_hydrodyn_ss(fit, tmp_path / "plat.ss")
    problems, errors = run_case(tmp_path, ds, files, [20132.0], ss, band=(0.2, 1.3))
    _assert_good(problems, errors, fit.dofs)


# ----------------------------------------------------------------------------- two bodies


def _ss_warned(fit, path):
    """The cylinders' pitch pairs near the top of the band (2 rad/s) make the export predict up
    to 6.6 % at one in-band frequency at RdtnDT = 0.05 s and say so; the RMS over the run's
    eight frequencies, which the test holds to 5 %, is smaller (measured 2.3-3.4 %)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*HydroDyn integrating this model", CumminsWarning)
        return write_hydrodyn_ss(fit, path)


@pytest.mark.slow  # a 12-DOF fit (~30 s) for a run this driver cannot do (see the xfail)
def test_two_cylinders_as_two_hydrodyn_bodies(driver, tmp_path):
    # HydroDyn models the pair as NBody = 2 with NBodyMod = 1 (one WAMIT data set of
    # 12 DOFs, coupled): the .ss carries 12 flags and 12 B columns / C rows (a single body
    # has exactly 6 DOFs in the .ss, so "12 DOFs in one body" cannot be written). Both bodies
    # move with the platform reference point (the driver prescribes one rigid motion), so
    # each body's velocity is v + ω × r_b with r_b its reference point, Capytaine's rotation
    # centre (∓5, 0, −2.5) m; the steady state uses the data's 12 × 12 K(jω).
    ds = _read(DATA / "capytaine" / "two_cylinders_deep.nc")
    fit = _fit(ds)
    (tmp_path / "wamit").mkdir()
    files = cummins.write_wamit(ds, tmp_path / "wamit" / "plat", model=fit)
    ss = _ss_warned(fit, tmp_path / "plat.ss")
    assert ss.read_text().splitlines()[1].split()[:12] == ["1"] * 12
    import xarray as xr

    with xr.open_dataset(DATA / "capytaine" / "two_cylinders_deep.nc") as raw:
        ref = [tuple(float(v) for v in c) for c in raw.rotation_center.values]
    assert ref == [(-5.0, 0.0, -2.5), (5.0, 0.0, -2.5)]
    vol = [np.pi * 2.5**2 * 5.0] * 2  # R = 2.5 m, draft 5 m (data README)
    problems, errors = run_case(tmp_path, ds, files, vol, ss, band=(0.2, 2.0), n_bodies=2,
                                ref=ref)
    # yaw of a body of revolution has no radiation force: nothing to compare there
    keep = [k for k, d in enumerate(fit.dofs) if not d.endswith("Yaw")]
    _assert_good(problems, {m: e[keep] for m, e in errors.items()},
                 [fit.dofs[k] for k in keep])


# ----------------------------------------------------------------------------- the reader


def _fortran_forms(text: str) -> str:
    """The same .ss in other list-directed forms HydroDyn reads: runs of zeros as ``k*0.0``,
    exponents without their letter (``1.5+03``), D exponents, a row ended by ``/`` after its
    last non-zero value, a row wrapped onto two lines, an extra value after a row."""
    lines = text.splitlines()
    n = int(lines[2].split()[0])

    def compact(vals):
        out, zeros = [], 0
        for v in vals:
            if float(v) == 0.0:
                zeros += 1
                continue
            if zeros:
                out.append(f"{zeros}*0.0")
                zeros = 0
            out.append(v.replace("e", ""))  # 1.5e+03 -> 1.5+03
        return out, zeros

    for k in range(4, 4 + n):  # A: repeat counts, letterless exponents, '/' for the tail
        vals, tail = compact(lines[k].split())
        lines[k] = " ".join(vals) + (" /" if tail else "")
    b = lines[4 + n].split()  # first B row wrapped onto two lines
    lines[4 + n] = " ".join(b[:3]) + " ,"
    lines.insert(5 + n, ", ".join(b[3:]))
    lines[6 + n] = lines[6 + n].replace("e", "D") + " 123.0 and a comment"
    return "\n".join(lines) + "\n"


def test_list_directed_forms_read_the_same_in_hydrodyn_and_cummins(driver, semisub, tmp_path):
    ds, fit, files = semisub
    plain = write_hydrodyn_ss(fit, tmp_path / "plain.ss")
    other = tmp_path / "other.ss"
    other.write_text(_fortran_forms(plain.read_text()))
    ref = cummins.read_hydrodyn_ss(plain)
    with pytest.warns(CumminsWarning, match="Severe"):  # the wrapped row's extra line
        got = cummins.read_hydrodyn_ss(other)
    for name in ("A", "B", "C"):
        assert np.array_equal(getattr(got, name), getattr(ref, name)), name
    out = {}
    for label, ss in (("plain", plain), ("other", other)):
        plat = Platform(files={**files, "ss": ss}, rho=1025.0, g=9.81, depth=np.inf,
                        volume=[50713.9])
        inp = write_deck(tmp_path / label, plat, rdtn_mod=2, rdtn_dt=RDTN_DT, dt=RDTN_DT,
                         n_steps=2000)
        ms = in_band_sine(ds, (0.2, 1.3), 8, 1.0, 0.01, ramp=RAMP)
        t = np.arange(2001) * RDTN_DT
        write_motion(tmp_path / label, t, *ms.motion(t))
        out[label] = run_driver(inp)
    assert not out["plain"].problems(), out["plain"].problems()
    # HydroDyn flags the wrapped row's extra line as Severe, then reads the same values
    msg = ("SS_Rad_Init:Error in the input file .ss: The size of the matrices does not "
           "correspond to the number of states!")
    assert msg in out["other"].text
    probs = out["other"].problems()  # and nothing else: finite output, exit 0, one message
    assert len(probs) == 1 and probs[0].count("Error") == 1 and "SS_Rad_Init:Error" in probs[0]
    cols = [out["plain"].names.index(c) for c in rdt_channels(1)]
    assert np.array_equal(out["other"].data[:, cols], out["plain"].data[:, cols])


def test_reader_refuses_what_breaks_hydrodyn(driver, semisub, tmp_path):
    # A DOF flagged 0 (what --dofs used to write) and states per DOF that do not add up:
    # measured, the driver aborts on the first (SIGABRT, "free(): invalid size") and prints
    # "SS_Rad_Init:Error ..." then runs on misread matrices (exit 0) on the second;
    # read_hydrodyn_ss refuses both.
    ds, fit, files = semisub
    lines = write_hydrodyn_ss(fit, tmp_path / "plain.ss").read_text().splitlines()
    flag0 = lines.copy()
    flag0[1] = "1 0 1 1 1 1" + flag0[1][11:]
    counts = lines.copy()
    per = [int(v) for v in counts[3].split()[:6]]
    per[0] += 1
    counts[3] = " ".join(map(str, per))
    for label, text, match in (("flag0", flag0, "flags must all be 1"),
                               ("counts", counts, "sum to")):
        ss = tmp_path / f"{label}.ss"
        ss.write_text("\n".join(text) + "\n")
        with pytest.raises(cummins.FileFormatError, match=match):
            cummins.read_hydrodyn_ss(ss)
        plat = Platform(files={**files, "ss": ss}, rho=1025.0, g=9.81, depth=np.inf,
                        volume=[50713.9])
        inp = write_deck(tmp_path / label, plat, rdtn_mod=2, rdtn_dt=RDTN_DT, dt=RDTN_DT,
                         n_steps=400)
        t = np.arange(401) * RDTN_DT
        ms = in_band_sine(ds, (0.2, 1.3), 8, 1.0, 0.01, ramp=RAMP)
        write_motion(tmp_path / label, t, *ms.motion(t))
        run = run_driver(inp)
        assert run.problems(), f"{label}: the driver took it silently"


@pytest.mark.slow  # two 6-DOF fits
def test_two_cylinders_as_separate_hydrodyn_bodies(driver, tmp_path):
    # What this driver does run for two bodies: NBodyMod = 3, one WAMIT data set and one
    # 6-DOF .ss per body, body-to-body radiation neglected by HydroDyn in every RdtnMod. The
    # reference is then the data's K(jω) with the body-to-body blocks set to zero.
    import xarray as xr

    ds = _read(DATA / "capytaine" / "two_cylinders_deep.nc")
    with xr.open_dataset(DATA / "capytaine" / "two_cylinders_deep.nc") as raw:
        ref = [tuple(float(v) for v in c) for c in raw.rotation_center.values]
    six = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    files, ss, dofs = [], [], []
    for b in (1, 2):
        names = [f"cyl{b}__{d}" for d in six]
        sub = ds.sel(influenced_dof=names, radiating_dof=names).assign_coords(
            influenced_dof=six, radiating_dof=six)
        (tmp_path / f"body{b}").mkdir()
        fit_b = _fit(sub)
        files.append(cummins.write_wamit(sub, tmp_path / f"body{b}" / "plat", model=fit_b))
        ss.append(_ss_warned(fit_b, tmp_path / f"body{b}" / "plat.ss"))
        dofs += names

    def uncoupled(K):
        K = K.copy()
        K[:, :6, 6:] = 0.0
        K[:, 6:, :6] = 0.0
        return K

    vol = [np.pi * 2.5**2 * 5.0] * 2  # R = 2.5 m, draft 5 m (data README)
    problems, errors = run_case(tmp_path, ds, files, vol, ss, band=(0.2, 2.0), n_bodies=2,
                                ref=ref, kernel=uncoupled)
    keep = [k for k, d in enumerate(dofs) if not d.endswith("Yaw")]  # no yaw radiation
    _assert_good(problems, {m: e[keep] for m, e in errors.items()}, [dofs[k] for k in keep])
