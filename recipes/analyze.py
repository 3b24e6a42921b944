#!/usr/bin/python3
"""Run one shearcell-analyze call for the workflow.

    analyze.py --bindir DIR --out FILE [--allow-failure] -- SUBCOMMAND ARG...

Arguments starting with '=' are expressions in T0, T (start and end of the run, s) and Tw (its
wall period, s), read from the first run file among the arguments (python/shearcell open_run;
registry.eval_arg), so time windows follow the run actually on disk. The JSON summary goes to FILE.json beside the result.

With --allow-failure (used for fits across runs, whose success depends on the physics, e.g. no
transition found in a short run) a failed call still produces FILE: an HDF5 file whose root
attribute `failed` holds the error line, which the plots show instead of a fit.
"""
import argparse
import os
import subprocess
import sys

import h5py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import registry  # noqa: E402

sys.path.insert(0, os.path.join(registry.ROOT, "python"))
from shearcell import open_run  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bindir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--allow-failure", action="store_true")
    ap.add_argument("args", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    runs = [x for x in args if x.endswith(".h5") and os.path.exists(x)]
    if any(x.startswith("=") for x in args):
        run = open_run(runs[0])
        T0, T, Tw = run.t_start, run.t_end, run.wall_period
        args = [registry.eval_arg(x, T0, T, Tw) for x in args]
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    cmd = [os.path.join(a.bindir, "shearcell-analyze"), *args, "--out", a.out, "--summary", "json"]
    print(" ".join(cmd), file=sys.stderr, flush=True)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sys.stderr.write(p.stderr)
    if p.returncode == 0:
        with open(a.out + ".json", "w") as f:
            f.write(p.stdout)
        return 0
    if not a.allow_failure:
        return p.returncode
    message = (p.stderr.strip().splitlines() or [f"exit status {p.returncode}"])[-1]
    with h5py.File(a.out, "w") as f:
        f.attrs["failed"] = message
        f.attrs["command_line"] = " ".join(cmd)
    with open(a.out + ".json", "w") as f:
        f.write("{}\n")
    print(f"analyze.py: recorded the failure in {a.out}: {message}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
