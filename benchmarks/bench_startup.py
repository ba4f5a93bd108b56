"""Start-up time of ``import cummins`` and ``cummins --help`` against ``python -c pass``.

Each command runs in a fresh interpreter (the way a user meets it), ``--repeat`` times after
one warm-up run, and the median wall time is printed with its ratio to the baseline measured
in the same run (``python -c pass``: the interpreter's own start-up, which no package can
avoid). Byte-code is cached in a temporary folder (``PYTHONPYCACHEPREFIX``) as in a normal
installation, where pip compiles the sources once; without a cache every run compiles
the CLI modules again.

Targets (issue 17): ``import cummins`` ≤ 0.3 s and ``cummins --help`` ≤ 0.5 s. Also listed:
which heavy libraries each command loads (none should be).

Run: ``.venv/bin/python benchmarks/bench_startup.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HEAVY = ("numpy", "scipy", "xarray", "matplotlib", "netCDF4", "control")

COMMANDS = {
    "python -c pass": "pass",
    "import cummins": "import cummins",
    "cummins --help": "import sys; from cummins.cli import main; sys.argv[0] = 'cummins'; "
                      "raise SystemExit(main(['--help']))",
    "cummins simulate --help": "import sys; from cummins.cli import main; "
                               "raise SystemExit(main(['simulate', '--help']))",
}
TARGETS = {"import cummins": 0.3, "cummins --help": 0.5}


def _time(code: str, env: dict[str, str], repeat: int) -> float:
    cmd = [sys.executable, "-c", code]
    subprocess.run(cmd, env=env, check=True, capture_output=True)  # warm-up: fills the cache
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def _loaded(code: str, env: dict[str, str]) -> list[str]:
    probe = ("import sys, io, contextlib\nwith contextlib.redirect_stdout(io.StringIO()):\n"
             "    try:\n" + "".join(f"        {ln}\n" for ln in code.split("; ")) +
             "    except SystemExit:\n        pass\n"
             f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], env=env, check=True,
                         capture_output=True, text=True)
    return [m for m in out.stdout.strip().split(",") if m]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = cache
        times = {name: _time(code, env, args.repeat) for name, code in COMMANDS.items()}
        base = times["python -c pass"]
        print(f"{'command':<26} {'median [s]':>10} {'× pass':>8} {'target':>8}  heavy modules")
        for name, code in COMMANDS.items():
            t = times[name]
            target = TARGETS.get(name)
            heavy = "" if name == "python -c pass" else (", ".join(_loaded(code, env)) or "none")
            mark = "" if target is None else (f"{target:.1f} s" + (" ok" if t <= target else
                                                                     " MISSED"))
            print(f"{name:<26} {t:>10.3f} {t / base:>8.2f} {mark:>8}  {heavy}")


if __name__ == "__main__":
    main()
