"""Session fixtures of the CLI tests: one fit of the bundled semisub, one demo run, one cylinder.

Each is made once through ``cummins.cli.main`` (as a user would) and shared, so the CLI tests
stay fast; tests that change files work on copies in their own tmp_path.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import pytest
from clirun import run


@pytest.fixture(scope="session")
def semisub() -> Path:
    with resources.as_file(resources.files("cummins") / "examples" / "semisub" / "semisub.1") as p:
        yield Path(p)


@pytest.fixture(scope="session")
def fitted(tmp_path_factory, semisub):
    """`cummins fit semisub.1 -o model.nc --save-config run.toml --json` in a session folder."""
    d = tmp_path_factory.mktemp("fit")
    code, out, err = run(["fit", semisub, "-o", d / "model.nc", "--save-config", d / "run.toml",
                          "--json"])
    assert code == 0, err
    return {"dir": d, "model": d / "model.nc", "config": d / "run.toml", "json": json.loads(out),
            "stderr": err}


@pytest.fixture(scope="session")
def cylinder_model(tmp_path_factory, data_dir):
    """A fitted model of the Capytaine cylinder in heave (it has M, G and excitation)."""
    d = tmp_path_factory.mktemp("cyl")
    data = data_dir / "capytaine" / "cylinder_heave_deep.nc"
    code, _, err = run(["fit", data, "-o", d / "cyl.nc", "-q"])
    assert code == 0, err
    return d / "cyl.nc"


@pytest.fixture(scope="session")
def demo(tmp_path_factory):
    """`cummins demo -o DIR --json`: the whole pipeline on the bundled example."""
    d = tmp_path_factory.mktemp("demo") / "demo-out"
    code, out, err = run(["demo", "-o", d, "--json"])
    assert code == 0, err
    return {"dir": d, "json": json.loads(out), "stderr": err}
