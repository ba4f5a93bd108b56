"""The import graph of the package: arrows run one way.

The graph is read with :mod:`ast` from ``src/cummins`` (imports inside functions count: a
function-level import is still an arrow, only a deferred one). ``if TYPE_CHECKING:`` blocks do
not count, since they never run.

There is no cycle: ``validate`` judges and ``identify`` fits, and the passivity enforcement
(which fits) lives in ``identify`` above the exact tests of ``validate.passivity`` that
certify it. (The last cycle, enforcement in ``validate.passivity`` reaching back into
``identify``, went when the enforcement moved; ``validate.metrics`` left it when the rational
response K̂(jω) moved to :mod:`cummins.lti`, below both.)
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "cummins"

def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
            if name == "TYPE_CHECKING":
                for inner in node.body:
                    skip.update(id(n) for n in ast.walk(inner))
    return skip


def import_graph() -> dict[str, set[str]]:
    """Module → the package modules it imports (at any level of the file)."""
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                if module.split(".")[0] != "cummins":
                    continue
                for alias in node.names:
                    sub = f"{module}.{alias.name}"
                    targets.append(sub if sub in files else module)
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name.split(".")[0] == "cummins"]
            for target in targets:
                while target not in files and "." in target:
                    target = target.rpartition(".")[0]
                if target != name and target in files:
                    graph[name].add(target)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's components of more than one module (iterative: no recursion limit)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[set[str]] = []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(comp)
    return found


def test_graph_reader_finds_a_planted_cycle():
    # the checker itself: a → b → c → a is one component, d hangs off it
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert strongly_connected(graph) == [{"a", "b", "c"}]
    assert strongly_connected({"a": {"b"}, "b": set()}) == []


def test_graph_sees_the_package():
    graph = import_graph()
    # a few arrows that must be there if the reader works (top-level and relative imports)
    assert "cummins.models" in graph["cummins.realize"]
    assert "cummins.errors" in graph["cummins.kernels"]
    assert len(graph) > 30


def test_no_import_cycle():
    cycles = [sorted(c) for c in strongly_connected(import_graph())]
    assert not cycles, f"import cycle(s): {cycles}"


def test_validate_sits_below_identify():
    # validate judges without fitting (identify imports it, never the other way)
    graph = import_graph()
    for m in (m for m in graph if m.startswith("cummins.validate")):
        assert not any(t.startswith("cummins.identify") for t in graph[m]), (m, graph[m])


def test_passivity_tests_sit_below_the_enforcement():
    # the exact tests certify what the enforcement (identify) returns
    graph = import_graph()
    for m in ("enforce_siso", "enforce_mimo", "perturb"):
        assert "cummins.validate.passivity" in graph[f"cummins.identify.{m}"], m


def test_metrics_and_lti_sit_below_identify():
    # the fit metrics judge a model without importing the fitting; lti imports nothing
    graph = import_graph()
    assert not any(m.startswith("cummins.identify") for m in graph["cummins.validate.metrics"])
    assert graph["cummins.lti"] == set()


def test_models_sit_below_simulation():
    # the data classes import nothing that builds, fits or simulates
    graph = import_graph()
    allowed = {"cummins.errors", "cummins.conventions", "cummins.records"}
    assert graph["cummins.models"] <= allowed, graph["cummins.models"] - allowed
    # and the records they hold import nothing of the package but its errors
    assert graph["cummins.records"] <= {"cummins.errors"}, graph["cummins.records"]


#: Test folders that mirror no package of src/cummins, with the reason.
TEST_FOLDERS_OF_THEIR_OWN = {
    "data": "the bundled data files the tests read (README gives each file's provenance)",
    "clients": "the exported files loaded by other programs (HydroDyn driver, GNU Octave)",
}


def test_test_folders_mirror_src():
    # tests/<pkg>/ holds the tests of src/cummins/<pkg>/ (e.g. the writers of cummins.io in
    # tests/io), so a module's tests are found where the module is
    tests = Path(__file__).resolve().parent
    folders = {p.name for p in tests.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))}
    packages = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    stray = folders - packages - set(TEST_FOLDERS_OF_THEIR_OWN)
    assert not stray, f"test folders with no package of that name in src/cummins: {sorted(stray)}"


def test_time_domain_sits_above_the_models_and_below_the_fitting():
    # the Cummins equation in time is built from models and kernels; it neither fits nor
    # judges, and the layers beneath it do not reach up to it
    graph = import_graph()
    td = {m for m in graph if m.startswith("cummins.timedomain")}
    above = ("cummins.identify", "cummins.validate", "cummins.cli", "cummins.report",
             "cummins.plot")
    for m in td:
        assert not any(t.startswith(above) for t in graph[m]), (m, graph[m])
    for low in ("cummins.models", "cummins.kernels", "cummins.realize", "cummins.lti",
                "cummins.hydro", "cummins.conventions", "cummins.errors"):
        assert not graph[low] & td, (low, graph[low] & td)


def _private_names(source: str, module: str) -> set[tuple[str, str, str]]:
    """(module, imported-from as written, name) of every ``from … import _name`` of the
    package in ``source`` (function-level imports included)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and (
                node.level or (node.module or "").split(".")[0] == "cummins"):
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    found.add((module, node.module or "", alias.name))
    return found


def private_imports() -> set[tuple[str, str, str]]:
    """:func:`_private_names` of every module of the package."""
    found: set[tuple[str, str, str]] = set()
    for path in PACKAGE.rglob("*.py"):
        found |= _private_names(path.read_text(encoding="utf-8"), _module_name(path))
    return found


def test_the_private_import_reader_sees_them():
    src = ("from .core import _basis, fit_rational\n"
           "def f():\n    from cummins.config import _load_toml\n"
           "import numpy as _np\nfrom numpy import _core\nfrom . import __version__\n")
    assert _private_names(src, "cummins.identify.joint") == {
        ("cummins.identify.joint", "core", "_basis"),
        ("cummins.identify.joint", "cummins.config", "_load_toml"),
    }


def test_no_private_name_crosses_a_module():
    # a module's private names are its own: what another module needs is made public or moved
    found = sorted(private_imports())
    assert not found, f"private names imported from another module: {found}"
