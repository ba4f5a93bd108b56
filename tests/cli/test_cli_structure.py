"""The shape of the cli/ package: thin commands, no function too long to follow.

A function's length is its lines of code (:mod:`code_length`): over ``LIMIT`` a function needs
a reason, in a comment ``# long: ...`` on the line above its ``def``. The limit itself is held
for the whole package, cli/ included, by tests/test_function_length.py.
"""

from __future__ import annotations

from code_length import LIMIT, code_lines


def test_the_counter_counts_code_only():
    body = "\n".join(f"    x{k} = {k}" for k in range(LIMIT + 1))
    src = f'def f():\n    """doc\n\n    more doc\n    """\n    # a comment\n\n{body}\n'
    assert code_lines(src) == {"f": LIMIT + 2}
    assert code_lines("# long: a table of cases\n" + src) == {}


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
