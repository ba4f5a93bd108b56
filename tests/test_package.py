"""The public namespace: every exported name resolves, and importing is light."""

from __future__ import annotations

import subprocess
import sys

import cummins


def test_every_public_name_resolves():
    missing = [n for n in cummins.__all__ if getattr(cummins, n, None) is None]
    assert missing == []


def test_import_does_not_load_optional_dependencies():
    code = "import sys, cummins; print(','.join(m for m in ('matplotlib', 'control') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == ""
