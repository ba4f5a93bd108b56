"""FitInfo, the typed record of a coupling's fit (``CouplingFit.info``): it reads as the dict it
replaced, refuses what it does not declare, and a model file keeps what another version wrote.
"""

from __future__ import annotations

import ast
import dataclasses
import doctest
import json
from pathlib import Path

import netCDF4
import numpy as np
import pytest

import cummins
from cummins import FileFormatError, ModelError, read_model, write_model
from cummins import records as records_module
from cummins.records import CumminsInfo, FitInfo, ModelInfo


@pytest.fixture(scope="module")
def semisub_hydro(data_dir):
    return cummins.read_hydro(data_dir / "mss" / "semisub" / "semisub.1")


def test_the_module_example_runs():
    tests = doctest.DocTestFinder(recurse=False).find(records_module, "cummins.records",
                                                       globs={})
    out: list[str] = []
    assert tests and tests[0].examples
    assert doctest.DocTestRunner().run(tests[0], out=out.append).failed == 0, "".join(out)


def test_reads_as_a_mapping_of_the_set_entries():
    d = {"order_rule": "given", "iterations": 7, "causality": {"consistent": True}}
    info = FitInfo.of(d)
    assert info == d and dict(info) == d and len(info) == 3
    assert {**info, "converged": False} == {**d, "converged": False}
    assert "iterations" in info and "converged" not in info and info.get("converged") is None
    with pytest.raises(KeyError):
        info["converged"]
    assert info.iterations == 7 and info.converged is None
    assert json.loads(json.dumps(dict(info))) == d
    # declaration order, whatever order the mapping had
    assert list(FitInfo.of(dict(reversed(list(d.items()))))) == list(info)
    assert FitInfo.of(info) is info and FitInfo.of(None) == {} and FitInfo() == {}


def test_a_changed_copy_is_checked_too():
    info = FitInfo.of({"iterations": 3})
    assert dataclasses.replace(info, converged=True) == {"iterations": 3, "converged": True}
    with pytest.raises(ModelError, match=r"CouplingFit.info.converged must be True or False"):
        dataclasses.replace(info, converged="yes")


@pytest.mark.parametrize(("entry", "value", "kind"), [
    ("iterations", 2.5, "an integer"),
    ("iterations", True, "an integer"),
    ("peak_ratio", "1.2", "a number"),
    ("requirements_met", 1, "True or False"),
    ("order_rule", 3, "a string"),
    ("requirements_not_met", "relerrK", "a list"),
    ("causality", [1, 2], "a mapping"),
])
def test_a_value_of_the_wrong_kind_is_refused(entry, value, kind):
    with pytest.raises(ModelError, match=rf"CouplingFit.info.{entry} must be {kind}"):
        FitInfo.of({entry: value})


def test_numpy_scalars_are_numbers():
    info = FitInfo.of({"iterations": np.int64(4), "peak_ratio": np.float64(1.5),
                       "converged": np.bool_(True)})
    assert info.iterations == 4 and info.peak_ratio == 1.5 and info.converged


def test_an_undeclared_entry_is_refused_unless_read_from_a_file():
    with pytest.raises(ModelError, match=r"unknown entry 'order_rul'.*order_rule"):
        FitInfo.of({"order_rul": "given"})
    with pytest.raises(ModelError, match="unknown entry 'later'"):
        cummins.CouplingFit(
            influenced_dof="Heave", radiating_dof="Heave", order=1, num=[0.0], den=[1.0, 1.0],
            A=[[-1.0]], B=[[1.0]], C=[[0.0]], D=[[0.0]], stable=True, passive=True,
            metrics={}, band=(0.1, 1.0), omega=[0.1, 1.0], info={"later": 1})
    info = FitInfo.of({"iterations": 2, "later": {"x": 1}}, strict=False)
    assert info.extra == {"later": {"x": 1}}
    assert dict(info) == {"iterations": 2, "later": {"x": 1}} and info["later"] == {"x": 1}


@pytest.mark.parametrize("record", [FitInfo, ModelInfo, CumminsInfo])
def test_every_entry_says_what_it_holds(record):
    # the meaning given where the entry is declared, and shown by help()
    fields = [f for f in dataclasses.fields(record) if f.name != "extra"]
    assert fields
    for f in fields:
        assert len(f.metadata.get("doc", "")) > 10, f.name  # a sentence, not a stub
        assert f"    {f.name} : {f.type}" in record.__doc__, f.name
    assert "    extra : Mapping[str, Any]" in record.__doc__


def test_the_models_hold_their_records(semisub_hydro):
    fit = cummins.fit_radiation(semisub_hydro, couplings=[("Heave", "Heave")], order=6,
                                workers=1)
    rm = cummins.radiation_model(fit)
    assert isinstance(rm.info, ModelInfo) and rm.info.n_states == rm.n_states == 6
    with pytest.raises(ModelError, match=r"RadiationModel.info: unknown entry 'n_state'"):
        dataclasses.replace(rm, info={"n_state": 6})
    cm = cummins.cummins_model(rm, mass=np.eye(6), stiffness=np.eye(6),
                               added_mass_inf=np.eye(6))
    assert isinstance(cm.info, CumminsInfo) and cm.info.n_radiation_states == 6
    with pytest.raises(ModelError, match=r"CumminsModel.info.n_radiation_states must be an"):
        dataclasses.replace(cm, info={"n_radiation_states": 6.5})


def test_a_fit_records_only_declared_entries(semisub_hydro):
    # the strict record is what a fit returns: what it recorded is all declared, and typed
    fit = cummins.fit_coupling(semisub_hydro, "Heave", "Heave", order=6)
    assert isinstance(fit.info, FitInfo) and fit.info.extra == {}
    assert fit.info.order_rule == "given" and fit.info.requirements_met is not None
    assert isinstance(fit.info.kernel_time, dict) and fit.info.metrics_all_band["points"] > 0


@pytest.fixture(scope="module")
def model_file(semisub_hydro, tmp_path_factory):
    fit = cummins.fit_radiation(semisub_hydro, couplings=[("Heave", "Heave")], order=6,
                                workers=1)
    return write_model(fit, tmp_path_factory.mktemp("m") / "m.nc")


def _set_info(path: Path, value: str) -> None:
    with netCDF4.Dataset(path, "a") as nc:
        nc.groups["c000"].setncattr("info", value)


def test_a_model_file_keeps_what_another_version_wrote(model_file, tmp_path):
    path = tmp_path / "other.nc"
    path.write_bytes(model_file.read_bytes())
    with netCDF4.Dataset(path) as nc:
        info = json.loads(nc.groups["c000"].getncattr("info"))
    _set_info(path, json.dumps({**info, "entry_of_a_later_version": [1, 2]}))
    back = read_model(path)
    c = back.couplings[("Heave", "Heave")]
    assert c.info.extra == {"entry_of_a_later_version": [1, 2]}
    assert c.info.order_rule == info["order_rule"]
    again = read_model(write_model(back, tmp_path / "again.nc"))
    assert dict(again.couplings[("Heave", "Heave")].info) == dict(c.info)


@pytest.mark.parametrize(("value", "message"), [
    ('["not", "an", "object"]', r"attribute c000.info is not a JSON object"),
    ('{"iterations": "seven"}', r"group c000 .*CouplingFit.info.iterations must be an integer"),
])
def test_a_damaged_info_names_the_file(model_file, tmp_path, value, message):
    path = tmp_path / "bad.nc"
    path.write_bytes(model_file.read_bytes())
    _set_info(path, value)
    with pytest.raises(FileFormatError, match=message) as e:
        read_model(path)
    assert "bad.nc" in str(e.value)


#: The modules of identify that build a coupling's info (enforce_siso's own "info" is the
#: record nested under passivity_enforcement; mimo_residues writes the MIMO model's).
COUPLING_INFO_FILES = ("order.py", "core.py", "joint.py", "radiation.py", "perturb.py",
                       "enforce_mimo.py")
#: Names under which identify builds what becomes a coupling's info.
INFO_NAMES = {"info", "extra", "extra_", "new_info"}
#: Entries written there that never reach a CouplingFit, with why: make_coupling_fit takes
#: "passive_after" as the caller's certificate and removes it.
TRANSIENT = {"passive_after"}


def _written_entries(path: Path) -> dict[str, int]:
    """String keys written into a dict named in INFO_NAMES (``x["k"] = ...``, ``x.update(k=...)``)
    or into a candidate's ``c["extra"] = {...}``, with a line of each."""
    out: dict[str, int] = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Assign):
            for t in node.targets:
                if (isinstance(t, ast.Subscript) and isinstance(t.value, ast.Name)
                        and t.value.id in INFO_NAMES and isinstance(t.slice, ast.Constant)):
                    out.setdefault(t.slice.value, node.lineno)
                if (isinstance(t, ast.Subscript) and isinstance(t.slice, ast.Constant)
                        and t.slice.value == "extra" and isinstance(node.value, ast.Dict)):
                    for k in node.value.keys:
                        if isinstance(k, ast.Constant):
                            out.setdefault(k.value, node.lineno)
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "update" and isinstance(node.func.value, ast.Name)
                and node.func.value.id in INFO_NAMES):
            for kw in node.keywords:
                if kw.arg:
                    out.setdefault(kw.arg, node.lineno)
    return out


def test_every_entry_identify_writes_is_declared():
    # a static net under the strict record: an entry written on a path no test reaches (the
    # dense-grid screen's, which a real Nemoh file reached first) must be declared too
    src = Path(cummins.__file__).parent / "identify"
    declared = {f.name for f in dataclasses.fields(FitInfo)}
    found = {f"{p.name}:{line} {k}" for p in (src / f for f in COUPLING_INFO_FILES)
             for k, line in _written_entries(p).items()
             if isinstance(k, str) and k not in declared and k not in TRANSIENT}
    assert not found, f"entries written into a coupling's info but not declared: {found}"


def test_the_static_net_sees_the_screen_entry():
    # the reader finds what it is for (so that the test above cannot pass by finding nothing)
    src = Path(cummins.__file__).parent / "identify" / "order.py"
    seen = _written_entries(src)
    assert "passivity_screen" in seen and "relerrK_before_enforcement" in seen


def test_in_use_an_undeclared_entry_costs_no_model(monkeypatch, caplog):
    # outside the tests (records.STRICT False) a step that records an entry not yet declared
    # keeps it in extra and says so in the log, instead of ending the user's fit (what a real
    # Nemoh file met before passivity_screen was declared)
    monkeypatch.setattr(records_module, "STRICT", False)
    with caplog.at_level("WARNING", logger="cummins.records"):
        info = FitInfo.of({"iterations": 3, "not_yet_declared": 1.0})
    assert info.extra == {"not_yet_declared": 1.0} and info.iterations == 3
    assert "undeclared entries ['not_yet_declared'] kept in extra" in caplog.text
    # a wrong kind is refused all the same: it would be a wrong record, not a missing line
    with pytest.raises(ModelError, match="iterations must be an integer"):
        FitInfo.of({"iterations": "3"})


def test_the_test_suite_holds_records_to_their_declarations():
    assert records_module.STRICT is True  # set by tests/conftest.py
