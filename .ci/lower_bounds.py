"""Print pip requirements that pin every dependency of pyproject.toml to its declared minimum.

Used by .ci/run's lower-bounds job: ``name>=X`` becomes ``name==X`` for the core dependencies
and the ``plot`` and ``control`` extras, so the job tests exactly the versions pyproject
promises the package works with, and cannot drift from them. The test runner's own packages
(pytest, hypothesis, pytest-xdist) are left to pip: they are not what users install, and an
older hypothesis draws other examples, so pinning it would test the runner, not the package.
A dependency without a ``>=`` minimum is refused: the job could not say what it tested.

Run: ``python .ci/lower_bounds.py [pyproject.toml]``; one requirement a line on stdout.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

_REQ = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(\[[^\]]*\])?\s*>=\s*([0-9][^,;\s]*)\s*$")


def pins(pyproject: Path) -> list[str]:
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    extras = project["optional-dependencies"]
    reqs = [*project["dependencies"], *extras["plot"], *extras["control"]]
    out: dict[str, str] = {}
    for req in reqs:
        m = _REQ.match(req)
        if m is None:
            raise SystemExit(f"{pyproject}: {req!r} has no single '>=' minimum to pin")
        name, version = m.group(1), m.group(3)
        key = re.sub(r"[-_.]+", "-", name).lower()
        if out.setdefault(key, f"{name}=={version}") != f"{name}=={version}":
            raise SystemExit(f"{pyproject}: {name} is given two different minimums")
    return list(out.values())


if __name__ == "__main__":
    default = Path(__file__).resolve().parent.parent / "pyproject.toml"
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else default
    print("\n".join(pins(path)))
