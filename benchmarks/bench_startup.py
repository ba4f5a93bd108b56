"""Start-up time of ``import cummins`` and ``cummins --help`` against ``python -c pass``.

Each command runs in a fresh interpreter (the way a user meets it), ``--repeat`` times after
one warm-up run, and the median wall time is printed with its ratio to the baseline measured
in the same run (``python -c pass``: the interpreter's own start-up, which no package can
avoid). Byte-code is cached in a temporary folder (``PYTHONPYCACHEPREFIX``) as in a normal
installation, where pip compiles the sources once; without a cache every run compiles
the CLI modules again.

Targets (issue 17): ``import cummins`` ≤ 0.3 s and ``cummins --help`` ≤ 0.5 s. Also listed:
which heavy libraries each command loads (none should be).

Run: ``.venv/bin/python benchmarks/bench_startup.py [--repeat N] [--against OTHER/src]``.
With ``--against``, every command also runs with ``OTHER/src`` first on ``PYTHONPATH`` (another
checkout, e.g. main's), interleaved run by run with this checkout's ``src``, and the ratio of
the two medians is printed: before/after figures of one run under the same load.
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


def _interleaved(code: str, envs: list[dict[str, str]], repeat: int) -> list[float]:
    """Median wall time of ``code`` under each environment, the runs alternating."""
    cmd = [sys.executable, "-c", code]
    for env in envs:  # warm-up: fills each cache
        subprocess.run(cmd, env=env, check=True, capture_output=True)
    runs: list[list[float]] = [[] for _ in envs]
    for _ in range(repeat):
        for k, env in enumerate(envs):
            t0 = time.perf_counter()
            subprocess.run(cmd, env=env, check=True, capture_output=True)
            runs[k].append(time.perf_counter() - t0)
    return [statistics.median(r) for r in runs]


def _compare(other: str, repeat: int) -> None:
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    with tempfile.TemporaryDirectory() as c1, tempfile.TemporaryDirectory() as c2:
        base = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        envs = [{**base, "PYTHONPATH": p, "PYTHONPYCACHEPREFIX": c}
                for p, c in ((other, c1), (here, c2))]
        print(f"{'command':<26} {'other [s]':>10} {'this [s]':>10} {'this/other':>10}")
        for name, code in COMMANDS.items():
            t_other, t_here = _interleaved(code, envs, repeat)
            print(f"{name:<26} {t_other:>10.3f} {t_here:>10.3f} {t_here / t_other:>10.2f}")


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
    ap.add_argument("--against", metavar="SRC",
                    help="another checkout's src folder to time interleaved with this one's")
    args = ap.parse_args()
    if args.against:
        _compare(args.against, args.repeat)
        return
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
