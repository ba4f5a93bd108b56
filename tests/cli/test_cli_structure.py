"""The shape of the cli/ package: thin commands, no function too long to follow.

A function's length is its lines of code: blank lines, comment lines and its docstring do not
count. Over :data:`LIMIT` a function needs a reason, in a comment ``# long: ...`` on the line
above its ``def``.
"""

from __future__ import annotations

import ast
from pathlib import Path

CLI = Path(__file__).resolve().parents[2] / "src" / "cummins" / "cli"
LIMIT = 80


def code_lines(source: str) -> dict[str, int]:
    """Function (qualified by its file's top-level name) -> its lines of code."""
    tree = ast.parse(source)
    lines = source.splitlines()
    out: dict[str, int] = {}
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        doc: set[int] = set()
        first = node.body[0]
        if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)):
            doc = set(range(first.lineno, (first.end_lineno or first.lineno) + 1))
        start = min([node.lineno] + [d.lineno for d in node.decorator_list])
        if start >= 2 and lines[start - 2].strip().startswith("# long:"):
            continue
        out[node.name] = sum(
            1 for k in range(start, (node.end_lineno or node.lineno) + 1)
            if k not in doc and lines[k - 1].strip() and not lines[k - 1].strip().startswith("#")
        )
    return out


def test_the_counter_counts_code_only():
    body = "\n".join(f"    x{k} = {k}" for k in range(LIMIT + 1))
    src = f'def f():\n    """doc\n\n    more doc\n    """\n    # a comment\n\n{body}\n'
    assert code_lines(src) == {"f": LIMIT + 2}
    assert code_lines("# long: a table of cases\n" + src) == {}


def test_no_function_in_cli_is_too_long():
    files = sorted(CLI.glob("*.py"))
    assert len(files) >= 8  # one module per command and the shared ones
    long = {f"{p.name}:{name}": n for p in files
            for name, n in code_lines(p.read_text(encoding="utf-8")).items() if n > LIMIT}
    assert not long, f"functions over {LIMIT} lines of code (split, or say why): {long}"


def test_help_imports_only_the_command_it_shows():
    # `cummins --help` lists the commands from cummins.cli.COMMANDS without importing their
    # modules; `cummins fit --help` imports fit's alone
    import subprocess
    import sys

    code = (
        "import sys, io, contextlib\n"
        "from cummins.cli import COMMANDS, main\n"
        "argv = sys.argv[1:]\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(argv) == 0\n"
        "print(','.join(c for c in COMMANDS if f'cummins.cli.{c}' in sys.modules))\n"
    )
    for argv, want in ((["--help"], ""), (["fit", "--help"], "fit"),
                       (["-q", "simulate", "--help"], "simulate")):
        out = subprocess.run([sys.executable, "-c", code, *argv], check=True,
                             capture_output=True, text=True)
        assert out.stdout.strip() == want, (argv, out.stdout)
