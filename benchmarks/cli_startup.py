"""Start-up of the command line: wall time of `piezostage --help` and of every command's --help,
each in a fresh process, against `python -c pass` and `python -c "import numpy, typer"` measured
in the same run (so the ratios hold on a loaded machine).

Goal (issue 14): every --help <= 0.3 s on an idle machine; heavy libraries (python-control,
scipy, numba, matplotlib, scikit-fem, gmsh, pymoo) are imported only by the commands that use
them (tests/core/test_cli_startup.py checks sys.modules). Median of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import typer

from piezostage.cli._main import app


def _wall(argv: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _commands(cmd, path=()):
    yield path
    for name, sub in getattr(cmd, "commands", {}).items():
        yield from _commands(sub, (*path, name))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--all", action="store_true", help="every command's --help, not a sample")
    args = ap.parse_args()
    py = sys.executable
    cli = [py, "-m", "piezostage"]
    base = _wall([py, "-c", "pass"], args.repeat)
    libs = _wall([py, "-c", "import numpy, typer"], args.repeat)
    paths = list(_commands(typer.main.get_command(app)))
    if not args.all:  # the root, one group, and the commands with the most options
        paths = [(), ("identify",), ("track",), ("fem", "harmonic"), ("simulate", "chirp"),
                 ("reproduce",)]
    print(f"python -c pass: {base:.3f} s;  python -c 'import numpy, typer': {libs:.3f} s "
          f"(median of {args.repeat})")
    rows = {}
    for path in paths:
        t = _wall([*cli, *path, "--help"], args.repeat)
        name = " ".join(("piezostage", *path, "--help"))
        rows[name] = t
        print(f"  {name:<42} {t:.3f} s  = {t / base:5.1f}x python, {t / libs:4.2f}x numpy+typer")
    worst = max(rows, key=rows.get)
    print(f"slowest: {worst} {rows[worst]:.3f} s ({rows[worst] / libs:.2f}x numpy+typer)")
    print(json.dumps({"python": base, "numpy_typer": libs, "help": rows}))


if __name__ == "__main__":
    main()
