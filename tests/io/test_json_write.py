"""cummins.io.json_write: the strict-JSON converter and the model's JSON export.

Known truth: the synthetic fit of tests/cli/synth_fits.py (the exact rational K̂ the data were
sampled from); what is read back from the JSON text must give the same K̂(jω).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli import synth_fits as S

from cummins.errors import OutputError
from cummins.io.json_write import MODEL_JSON_VERSION, dumps, jsonable, model_json, write_model_json


def test_jsonable_is_strict_json():
    obj = {("Heave", "Pitch"): np.array([1.0, np.inf]), "n": np.int64(3), "x": np.float32(0.5),
           "nan": math.nan, "ok": np.bool_(True)}
    out = jsonable(obj)
    assert out == {"Heave,Pitch": [1.0, "inf"], "n": 3, "x": 0.5, "nan": "nan", "ok": True}
    json.dumps(out, allow_nan=False)  # raises if any inf/nan literal were left
    assert json.loads(dumps(obj)) == out


def test_model_json_round_trip(tmp_path):
    fit = S.radiation_fit()
    path = write_model_json(fit, tmp_path / "m.json")
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["cummins_model_json"] == MODEL_JSON_VERSION and data["dofs"] == list(S.DOFS)
    assert data == jsonable(model_json(fit))
    w = np.array([0.1, 0.7, 2.5])
    for c in data["couplings"]:
        key = (c["influenced_dof"], c["radiating_dof"])
        # num/den and (A, B, C, D) read back from text give the truth's K̂(jω) (realisation
        # round-off only: the same coefficients, printed by repr)
        K = S.kernel(key, w)
        np.testing.assert_allclose(np.polyval(c["num"], 1j * w) / np.polyval(c["den"], 1j * w),
                                   K, rtol=1e-12)
        A, B, C = (np.asarray(c[k], dtype=float) for k in ("A", "B", "C"))
        Kss = np.array([(C @ np.linalg.solve(1j * x * np.eye(len(A)) - A, B))[0, 0] for x in w])
        np.testing.assert_allclose(Kss, K, rtol=1e-9)
    with pytest.raises(OutputError, match="exists"):
        write_model_json(fit, path)
    write_model_json(fit, path, overwrite=True)
