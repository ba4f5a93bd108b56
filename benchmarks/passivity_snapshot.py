"""Snapshot of passivity enforcement results, to check that a refactor changes no result.

Run: ``.venv/bin/python benchmarks/passivity_snapshot.py save BEFORE.npz`` on the old code,
then ``.venv/bin/python benchmarks/passivity_snapshot.py compare BEFORE.npz`` on the new (the
companion of ``fit_snapshot.py``, whose default fits rarely reach the thorough enforcement).
The snapshot holds, on the per-coupling (``passivity="check"`` and ``"diagonal"``) fits of the
MSS semisub and on the known-truth 2-DOF model of ``tests/passivity_cases.py``: the output
matrix C and the info numbers of :func:`~cummins.identify.enforce_siso.enforce_siso_passivity`
of every non-passive diagonal coupling, the new numerators and output matrices of
:func:`~cummins.identify.enforce_mimo.enforce_passivity` (of the fit with and without the
data, and of its assembled RadiationModel), of
:func:`~cummins.identify.enforce_mimo.enforce_radiation_passivity` and of
:func:`~cummins.identify.perturb.perturb_residues`, with their costs. ``compare`` prints, per
array, whether it is bit for bit the same and else the largest difference relative to the
array's largest entry.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import cummins

try:
    from cummins.identify.enforce_mimo import enforce_passivity, enforce_radiation_passivity
    from cummins.identify.enforce_siso import enforce_siso_passivity
    from cummins.identify.perturb import perturb_residues
except ImportError:  # the code before the enforcement moved to identify (to save a baseline)
    from cummins.validate.passivity import (  # type: ignore[no-redef]
        enforce_passivity,
        enforce_radiation_passivity,
        enforce_siso_passivity,
        perturb_residues,
    )
from cummins.kernels import kernel_response
from cummins.realize import radiation_model

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from fit_snapshot import save_or_compare  # noqa: E402  (beside this file)

SEMISUB = ROOT / "tests/data/mss/semisub/semisub.1"


def _fit_arrays(out: dict[str, np.ndarray], name: str, fit) -> None:
    for (i, j), c in fit.couplings.items():
        for field in ("num", "den", "C"):
            out[f"{name}/{i}-{j}/{field}"] = np.atleast_1d(np.asarray(getattr(c, field), float))


def _cost_arrays(out: dict[str, np.ndarray], name: str, cost) -> None:
    for key, row in sorted(cost.items()):
        out[f"{name}/cost/{key}"] = np.array([row[k] for k in sorted(row)], float)


def _enforcement(out: dict[str, np.ndarray], name: str, res) -> None:
    out[f"{name}/passive"] = np.array([res.passive, res.changed, res.iterations], float)
    out[f"{name}/model_C"] = np.asarray(res.model.C, float)
    if res.fit is not None:
        _fit_arrays(out, name, res.fit)
    _cost_arrays(out, name, res.cost)


def snapshot() -> dict[str, np.ndarray]:
    from passivity_cases import P1, Q, two_dof_fit

    out: dict[str, np.ndarray] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = cummins.read_hydro(SEMISUB)
        check = cummins.fit_radiation(ds, passivity="check", workers=1)
        diag = cummins.fit_radiation(ds, passivity="diagonal", workers=1)
        for (i, j), c in check.couplings.items():
            if c.is_diagonal and not c.passive:
                sel = {"influenced_dof": i, "radiating_dof": j}
                w = np.asarray(ds["omega"].values, float)
                keep = np.isin(w, c.omega)
                K = kernel_response(w[keep], ds["added_mass"].sel(sel).values[keep],
                                    ds["radiation_damping"].sel(sel).values[keep],
                                    c.added_mass_inf)
                C, info = enforce_siso_passivity(c.A, c.B, c.C, c.omega, K)
                out[f"siso/{i}-{j}/C"] = np.asarray(C, float)
                out[f"siso/{i}-{j}/info"] = np.array(
                    [float(info[k]) for k in ("passive", "changed", "iterations",
                                              "n_constraints", "relerrK_after", "CB_after")])
        known = two_dof_fit(P1, P1, Q)
        _enforcement(out, "known/fit", enforce_passivity(known))
        _enforcement(out, "known/model", enforce_passivity(radiation_model(known)))
        _enforcement(out, "semisub/fit+data", enforce_passivity(diag, ds))
        _enforcement(out, "semisub/model", enforce_passivity(radiation_model(diag)))
        _fit_arrays(out, "semisub/radiation", enforce_radiation_passivity(diag, ds))
        _enforcement(out, "semisub/perturb", perturb_residues(diag, ds, on_failure="warn"))
    return out


def main(argv: list[str]) -> int:
    return save_or_compare(argv, snapshot, __doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
