"""Run the CLI in-process with captured output."""

from __future__ import annotations

import contextlib
import io

from cummins.cli import main


def run(argv):
    """main(argv) with stdout/stderr captured: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()
