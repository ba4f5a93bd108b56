"""No function of the package too long to follow (the rule of the cli/ package, extended to
all of src/cummins).

Lengths are lines of code (:mod:`code_length`). A function over the limit needs a reason: a
comment ``# long: ...`` above its ``def``, or, for a file being rewritten on another branch
(where a comment now would only collide), an entry with its reason in :data:`ALLOWED`. The
allow-list is a ratchet: an entry whose function is gone or back under the limit must go.
"""

from __future__ import annotations

from pathlib import Path

from code_length import LIMIT, code_lines

SRC = Path(__file__).resolve().parents[1] / "src" / "cummins"

#: "path/in/the/package.py:function" over the limit -> why it is not split here
ALLOWED: dict[str, str] = {}


def _lengths() -> dict[str, int]:
    return {f"{p.relative_to(SRC).as_posix()}:{name}": n
            for p in sorted(SRC.rglob("*.py"))
            for name, n in code_lines(p.read_text(encoding="utf-8")).items()}


def test_the_counter_names_methods_and_nested_functions():
    src = ("class C:\n    def m(self):\n        return 1\n\n"
           "def f():\n    def g():\n        return 2\n    return g\n")
    assert code_lines(src) == {"C.m": 2, "f": 4, "f.g": 2}


def test_the_reader_sees_every_package():
    lengths = _lengths()
    seen = {k.split(":")[0].split("/")[0] for k in lengths}
    packages = {p.parent.name for p in SRC.glob("*/__init__.py")}
    assert packages <= seen and "realize.py" in seen, (packages - seen)
    assert len(lengths) > 500


def test_no_function_in_the_package_is_too_long():
    long = {k: n for k, n in _lengths().items() if n > LIMIT and k not in ALLOWED}
    assert not long, f"functions over {LIMIT} lines of code (split, or say why): {long}"


def test_the_allow_list_holds_only_long_functions():
    lengths = _lengths()
    stale = [k for k in ALLOWED if lengths.get(k, 0) <= LIMIT]
    assert not stale, f"no longer over {LIMIT} lines (remove from ALLOWED): {stale}"
