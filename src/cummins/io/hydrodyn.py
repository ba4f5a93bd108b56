"""OpenFAST HydroDyn state-space radiation file (``<WAMITFile>.ss``, ``RdtnMod = 2``).

Layout, as HydroDyn's ``SS_Rad_Init`` (``modules/hydrodyn/src/SS_Radiation.f90``) reads it:

====== ============================================================================
line   content
====== ============================================================================
1      header (any text; ``ReadCom``)
2      6·NBody integers 0/1: the DOFs the file models (``ReadAry``, list-directed, so
       text after the numbers is ignored)
3      N, the total number of states (``ReadVar``)
4      6·NBody integers: states per DOF, summing to N
5…     N rows of A (N values each), N rows of B (6·NBody values each), 6·NBody rows of
       C (N values each); B and C always span all 6·NBody DOFs
====== ============================================================================

HydroDyn counts every line after line 4 and requires ``(lines − 6·NBody) / 2 = N`` (integer
division, with the header counted), and ``N = Σ states per DOF``; a blank line at the end
therefore breaks the file. The model is ``ẋ = A x + B q̇`` and the radiation force is added to
the body loads as ``F_rad = C x`` (``WAMIT_CalcOutput``: ``m%F_Rdtn = m%SS_Rdtn_y%y``), so C
carries the minus sign relative to cummins' fluid-memory force μ = C_cummins x (F_rad = −μ).
Values are SI (N, N m, m/s, rad/s); q̇ is the body velocity in the WAMIT axes.

States come in contiguous blocks per DOF, in DOF order; the block of DOF j holds the states
driven by the velocity of DOF j (the couplings K̂_ij for all i), which is what HydroDyn uses
the states-per-DOF line for when it removes disabled DOFs.

Notes
-----
- OpenFAST's WAMIT module enables all 6·NBody DOFs (``SS_Rdtn_InitInp%enabledDOFs = 1``) and
  reports an error for a DOF enabled there but flagged 0 in the file. A file with disabled DOFs
  (``dofs=`` here) is therefore only useful to tools that honour the flags; the writer warns.
- HydroDyn stores the matrices in ``ReKi`` (single precision in default builds), so the
  realisation should be well scaled; cummins' modal realisations are.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..conventions import BODY_SEPARATOR, RIGID_DOFS, dof_names, rigid_dof_index
from ..errors import CumminsWarning, FileFormatError, ModelError
from ..models import RadiationModel
from ._files import atomic_output

__all__ = ["write_hydrodyn_ss", "read_hydrodyn_ss"]

_FORTRAN_SEP = re.compile(r"[\s,]+")


def _body_layout(dofs: Sequence[str]) -> tuple[list[str], np.ndarray]:
    """Body names in order of appearance and, for each model DOF, its index in 6·NBody."""
    bodies: list[str] = []
    slots = np.empty(len(dofs), dtype=int)
    for k, name in enumerate(dofs):
        r = rigid_dof_index(name)
        if r is None:
            raise ModelError(
                f"DOF {name!r} is not a rigid-body DOF ({', '.join(RIGID_DOFS)}); HydroDyn's "
                ".ss file has exactly 6 rigid-body DOFs per body"
            )
        body = name.rsplit(BODY_SEPARATOR, 1)[0] if BODY_SEPARATOR in name else ""
        if body not in bodies:
            bodies.append(body)
        slots[k] = 6 * bodies.index(body) + r
    if len(set(slots.tolist())) != len(slots):
        raise ModelError(f"DOF names {list(dofs)} map twice onto the same body DOF")
    if "" in bodies and len(bodies) > 1:
        raise ModelError(
            f"DOF names {list(dofs)} mix single-body names (Heave) with multibody names "
            "(body__Heave); use one style"
        )
    return bodies, slots


def _enabled_mask(
    dofs: Any, model_dofs: Sequence[str], slots: np.ndarray, n_full: int
) -> np.ndarray:
    """Boolean mask over the 6·NBody DOFs of the DOFs to write, from names or flags."""
    present = np.zeros(n_full, dtype=bool)
    present[slots] = True
    if dofs is None:
        return present
    items = list(dofs)
    if items and all(isinstance(d, str) for d in items):
        unknown = [d for d in items if d not in model_dofs]
        if unknown:
            raise ModelError(f"dofs: unknown DOF names {unknown}; the model has {list(model_dofs)}")
        mask = np.zeros(n_full, dtype=bool)
        mask[[slots[list(model_dofs).index(d)] for d in items]] = True
        return mask
    try:
        flags = np.array([int(f) for f in items])
    except (TypeError, ValueError) as exc:
        raise ModelError(f"dofs: expected DOF names or 0/1 flags, got {items!r}") from exc
    if flags.shape != (n_full,) or not np.isin(flags, (0, 1)).all():
        raise ModelError(f"dofs: expected {n_full} flags of 0 or 1 (6 per body), got {items!r}")
    mask = flags.astype(bool)
    missing = np.flatnonzero(mask & ~present)
    if missing.size:
        names = dof_names(n_full // 6)
        raise ModelError(
            f"dofs: DOFs {[names[k] for k in missing]} are flagged 1 but the model does not "
            "have them"
        )
    return mask


def _grouped(model: RadiationModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C and state_dof with the states in contiguous blocks per radiating DOF."""
    sd = model.state_dof
    nd = len(model.dofs)
    if sd.size and (sd.min() < 0 or sd.max() >= nd):
        raise ModelError(f"state_dof has entries outside 0..{nd - 1}")
    order = np.argsort(sd, kind="stable")
    A = model.A[np.ix_(order, order)]
    B = model.B[order]
    C = model.C[:, order]
    sd = sd[order]
    # The states-per-DOF line claims that block j is driven by velocity j alone and is not
    # driven by other blocks; check it rather than write a file that says something false.
    wrong_b = (B != 0.0) & (np.arange(nd)[None, :] != sd[:, None])
    if wrong_b.any():
        k, j = np.argwhere(wrong_b)[0]
        raise ModelError(
            f"state {int(order[k])} is listed under DOF {model.dofs[sd[k]]!r} but is also driven "
            f"by the velocity of {model.dofs[j]!r}; HydroDyn's states-per-DOF blocks need every "
            "state driven by one DOF (build the model with cummins.realize.radiation_model)"
        )
    cross = (A != 0.0) & (sd[:, None] != sd[None, :])
    if cross.any():
        k, m = np.argwhere(cross)[0]
        raise ModelError(
            f"A couples state {int(order[k])} (block {model.dofs[sd[k]]!r}) with state "
            f"{int(order[m])} (block {model.dofs[sd[m]]!r}); HydroDyn's per-DOF blocks must be "
            "independent"
        )
    return A, B, C, sd


def _fmt_row(values: np.ndarray) -> str:
    # 17 significant digits: the doubles come back bit for bit.
    return " ".join(f"{v:.16e}" for v in values)


def write_hydrodyn_ss(
    model: Any,
    path: str | Path,
    *,
    dofs: Sequence[str] | Sequence[int] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write a radiation model as OpenFAST HydroDyn's state-space file ``<WAMITFile>.ss``.

    Parameters
    ----------
    model
        A :class:`~cummins.models.RadiationFit` (assembled with
        :func:`cummins.realize.radiation_model`), a :class:`~cummins.models.RadiationModel`
        or a :class:`~cummins.models.CumminsModel`; SI units, DOFs Surge…Yaw (or
        ``<body>__Surge`` …) so that they map onto HydroDyn's 6·NBody DOFs.
    path
        Output file. HydroDyn opens ``<WAMITFile>.ss``, so name it after the WAMIT root.
    dofs
        DOFs to enable: names (a subset of the model's DOFs) or 6·NBody flags 0/1. Default:
        every DOF of the model. A disabled DOF loses its whole block of states (every coupling
        driven by its velocity), its B column and its C row are zero, and it is flagged 0.
        DOFs the model does not have are flagged 0 with no states.
    overwrite
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.

    Notes
    -----
    Written as HydroDyn's ``SS_Rad_Init`` reads it (module docstring): C = −C_cummins so that
    HydroDyn's F_rad = C x is the radiation force −μ of eq. (4), the states of each radiating
    DOF form one contiguous block, and the file has exactly 4 + 2N + 6·NBody lines. Values
    carry 17 significant digits, so :func:`read_hydrodyn_ss` returns the same matrices.
    """
    from ..interop import radiation_model_of

    rad = radiation_model_of(model)
    bodies, slots = _body_layout(rad.dofs)
    n_full = 6 * len(bodies)
    enabled = _enabled_mask(dofs, rad.dofs, slots, n_full)
    if dofs is not None and not enabled.any():
        raise ModelError("dofs: no DOF enabled; HydroDyn needs at least one")
    A, B, C, sd = _grouped(rad)
    keep_dof = enabled[slots]  # per model DOF
    keep = keep_dof[sd]
    A, B, C, sd = A[np.ix_(keep, keep)], B[keep], C[:, keep], sd[keep]
    n_states = int(keep.sum())
    if n_states == 0:
        raise ModelError("the enabled DOFs have no radiation states; nothing to write")
    B_full = np.zeros((n_states, n_full))
    C_full = np.zeros((n_full, n_states))
    for k, slot in enumerate(slots):
        if keep_dof[k]:
            B_full[:, slot] = B[:, k]
            C_full[slot, :] = -C[k, :]  # HydroDyn adds C x to the loads: F_rad = −μ
    per_dof = np.zeros(n_full, dtype=int)
    np.add.at(per_dof, slots[sd], 1)
    if dofs is not None and (~enabled).any():
        warnings.warn(
            f"{path}: DOFs flagged 0 in the .ss file; OpenFAST's HydroDyn enables all 6·NBody "
            "DOFs and reports an error for a DOF flagged 0, so use this file only with tools "
            "that honour the flags",
            CumminsWarning,
            stacklevel=2,
        )
    from .. import __version__

    names = ", ".join(b for b in bodies if b) or "one body"
    header = (
        f"cummins {__version__}: radiation state space (frequency-domain identification, "
        f"Perez & Fossen 2009), {names}; SI; dx/dt = A x + B qdot, F_rad = C x"
    )
    lines = [
        header,
        " ".join(str(int(f)) for f in enabled) + "    %Enabled DoFs",
        f"{n_states}    %Radiation states",
        " ".join(str(int(n)) for n in per_dof) + "    %Radiation states per DoF",
    ]
    lines += [_fmt_row(r) for r in A]
    lines += [_fmt_row(r) for r in B_full]
    lines += [_fmt_row(r) for r in C_full]
    target = Path(path)
    with atomic_output(target, overwrite=overwrite) as tmp:
        # newline="\n": one line per record on every platform; no blank line at the end,
        # which HydroDyn would count as a record.
        with open(tmp, "w", encoding="ascii", newline="\n") as fh:
            fh.write("\n".join(lines) + "\n")
    return target


# --------------------------------------------------------------------------------------------
# reader


def _tokens(text: str) -> list[str]:
    # Fortran list-directed input: values separated by blanks or commas.
    return [t for t in _FORTRAN_SEP.split(text.strip()) if t]


def _int_prefix(tokens: list[str]) -> list[int]:
    out = []
    for t in tokens:
        if not re.fullmatch(r"[+-]?\d+", t):
            break
        out.append(int(t))
    return out


def _floats(tokens: list[str], count: int, path: Path, line: int, what: str) -> np.ndarray:
    if len(tokens) != count:
        raise FileFormatError(
            f"{what} has {len(tokens)} values, expected {count}; HydroDyn reads {count} "
            "values per row and the rows must not wrap",
            path=path,
            line=line,
        )
    try:
        vals = np.array([float(t.replace("D", "E").replace("d", "e")) for t in tokens])
    except ValueError as exc:
        raise FileFormatError(f"{what}: not a number ({exc})", path=path, line=line) from exc
    if not np.all(np.isfinite(vals)):
        raise FileFormatError(f"{what}: non-finite value", path=path, line=line)
    return vals


def read_hydrodyn_ss(path: str | Path, *, n_bodies: int | None = None) -> RadiationModel:
    """Read an OpenFAST HydroDyn ``.ss`` file by ``SS_Rad_Init``'s rules, strictly.

    Parameters
    ----------
    path
        The ``.ss`` file.
    n_bodies
        NBody, if known. Default: from the number of flags on line 2 (a multiple of 6).

    Returns
    -------
    RadiationModel
        μ = C x with C = −C_file (cummins' sign: the radiation force is −μ), all 6·NBody DOFs
        (``Surge`` … or ``body1__Surge`` …), ``state_dof`` from the states-per-DOF line;
        ``info`` holds ``header``, ``enabled`` (the flags), ``states_per_dof`` and ``file``.

    Raises
    ------
    FileFormatError
        With the line number, for anything HydroDyn would reject or misread: a bad flag or
        count, a total that differs from the sum of states per DOF, a row with the wrong number
        of values, a non-number, or a line count other than 4 + 2N + 6·NBody.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii", errors="strict")
    except UnicodeDecodeError as exc:
        raise FileFormatError("is not an ASCII text file", path=p) from exc
    except OSError as exc:
        raise FileFormatError(f"cannot be read ({exc.strerror})", path=p) from exc
    lines = text.splitlines()
    if len(lines) < 4:
        raise FileFormatError(
            f"has {len(lines)} lines; a .ss file starts with 4 lines (header, enabled DOFs, "
            "number of states, states per DOF)",
            path=p,
        )
    flags = _int_prefix(_tokens(lines[1]))
    if n_bodies is None:
        if not flags or len(flags) % 6:
            raise FileFormatError(
                f"line 2 must start with 6·NBody flags 0/1 of the enabled DOFs; found "
                f"{len(flags)} integers",
                path=p,
                line=2,
            )
        n_bodies = len(flags) // 6
    n_full = 6 * int(n_bodies)
    if len(flags) < n_full:
        raise FileFormatError(
            f"line 2 has {len(flags)} integer flags, expected {n_full} (6 per body)", path=p, line=2
        )
    flags = flags[:n_full]
    if any(f not in (0, 1) for f in flags):
        raise FileFormatError(
            f"line 2: enabled-DOF flags must be 0 or 1, got {flags}", path=p, line=2
        )
    n3 = _int_prefix(_tokens(lines[2]))
    if not n3 or n3[0] < 1:
        raise FileFormatError(
            "line 3 must start with the number of states, a positive integer", path=p, line=3
        )
    n_states = n3[0]
    per_dof = _int_prefix(_tokens(lines[3]))
    if len(per_dof) < n_full or any(k < 0 for k in per_dof[:n_full]):
        raise FileFormatError(
            f"line 4 must hold {n_full} non-negative integers (states per DOF), got {per_dof}",
            path=p,
            line=4,
        )
    per_dof = per_dof[:n_full]
    if sum(per_dof) != n_states:
        raise FileFormatError(
            f"states per DOF sum to {sum(per_dof)} but line 3 gives {n_states} states "
            "(HydroDyn: 'the size of the matrices does not correspond to the number of states')",
            path=p,
            line=4,
        )
    expected = 4 + 2 * n_states + n_full
    if len(lines) != expected:
        raise FileFormatError(
            f"has {len(lines)} lines, expected {expected} = 4 + 2·{n_states} states + "
            f"{n_full} DOFs (HydroDyn counts every line, blank ones too)",
            path=p,
            line=min(len(lines), expected) + (1 if len(lines) > expected else 0),
        )
    row = 4
    A = np.empty((n_states, n_states))
    for k in range(n_states):
        A[k] = _floats(_tokens(lines[row]), n_states, p, row + 1, f"row {k + 1} of A")
        row += 1
    B = np.empty((n_states, n_full))
    for k in range(n_states):
        B[k] = _floats(_tokens(lines[row]), n_full, p, row + 1, f"row {k + 1} of B")
        row += 1
    C = np.empty((n_full, n_states))
    for k in range(n_full):
        C[k] = _floats(_tokens(lines[row]), n_states, p, row + 1, f"row {k + 1} of C")
        row += 1
    state_dof = np.repeat(np.arange(n_full), per_dof)
    return RadiationModel(
        A=A,
        B=B,
        C=-C,  # back to cummins' sign: μ = −F_rad
        D=np.zeros((n_full, n_full)),
        dofs=tuple(dof_names(int(n_bodies))),
        state_dof=state_dof,
        info={
            "header": lines[0],
            "enabled": [bool(f) for f in flags],
            "states_per_dof": [int(k) for k in per_dof],
            "file": str(p),
            "format": "hydrodyn_ss",
        },
    )
