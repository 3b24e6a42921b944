#!/usr/bin/python3
"""Bad-input sweep of the derived-quantity checks (issue 26; not a CI test, see --quick).

For every numeric configuration key (`shearcell keys`: name, unit, range) it takes the extremes of
the key's range (the smallest and largest allowed values: the smallest positive double for `> 0`,
the largest finite one where unbounded, negative extremes where allowed) and 1e308, and runs
`shearcell run` with each in every bottom mode (fixed, oscillating, stress) with and without glued
particles (top.glued = 0 / 100), and in the periodic box, the other settings small (1000 particles
in the default cell, 0.02 s) unless the key under test is one of them. Each run gets SIGTERM after
--cap seconds of wall clock (exit 75 with a checkpoint is fine) and SIGKILL 30 s later.

A case fails on exit status 1 (internal error) or 4, a death by a signal, no answer to SIGTERM, an
exit 2 without a message, or an exit 0, 3 or 75 with a non-finite number in any float dataset or
attribute of run.h5 or of the newest checkpoint. The NaNs docs/run-file.md documents are allowed:
the scaled velocity /profiles/*_vtheta_scaled when Omega_top = 0, and /profiles/y_nu of a bin
that never had volume inside the cell (its upper edge at or below the
bottom wall's highest position: A for an oscillating bottom, the highest /controller/yb of a
stress-controlled one). Prints a summary (cases, exit statuses, failures) and exits 1 on any failure.

  scripts/bad-input-sweep.py                    # everything (build/bin/shearcell)
  scripts/bad-input-sweep.py --quick            # one value per key, fixed bottom with and without glue
  scripts/bad-input-sweep.py --keys top.omega,run.start_time --jobs 2 --cap 5 --bin build/bin/shearcell
"""
import argparse
import concurrent.futures
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DBL_MAX = sys.float_info.max
SMALLEST = 5e-324
INT_MAX = 2**31 - 1

BASE = ["particles.n=1000", "run.duration=0.02", "run.checkpoint_wall=0", "output.profile_window=0.01",
        "output.snapshot_dt=0.01"]
COMBOS = [("fixed", 0), ("fixed", 100), ("oscillating", 0), ("oscillating", 100), ("stress", 0), ("stress", 100),
          ("periodic", 0)]


def read_keys(binary):
    """(name, unit, range) of every key, from the aligned table `shearcell keys` prints."""
    lines = subprocess.run([binary, "keys"], check=True, capture_output=True, text=True).stdout.splitlines()
    header = lines[0]
    cols = [header.index(c) for c in ("key", "unit", "default", "range", "description")]
    keys = []
    for line in lines[1:]:
        field = [line[cols[k]:cols[k + 1]].strip() for k in range(4)]
        keys.append((field[0], field[1], field[3]))
    return keys


def fmt(x):
    return repr(float(x)) if isinstance(x, float) else str(x)


def extremes(name, unit, rng):
    """The smallest and largest values the range allows, and 1e308; None for a key that is no number."""
    if unit in ("enum", "list", "path"):
        return None
    values = []
    if name == "cell.box":
        return ["0", "%r,%r,%r" % (SMALLEST, SMALLEST, SMALLEST), "3.31,3.31,3.31", "1e308,1e308,1e308"]
    if rng.startswith("integer"):
        if "2^64-1" in rng:
            return ["0", str(2**64 - 1), "1e308"]
        m = re.match(r"integer in \[(-?\d+), (-?\d+)\]", rng)
        if m:
            values = [m.group(1), m.group(2)]
        else:
            m = re.match(r"integer >= (-?\d+)", rng)
            values = [m.group(1), str(INT_MAX)]
        return values + ["1e308"]
    if rng == "any finite value":
        values = [-DBL_MAX, DBL_MAX, -1e308]
    elif rng == "> 0":
        values = [SMALLEST, DBL_MAX]
    elif rng == ">= 0":
        values = [0.0, DBL_MAX]
    elif re.match(r">= [0-9.e+-]+$", rng):
        values = [float(rng[3:]), DBL_MAX]
    elif re.match(r"in \[", rng) or re.match(r"in \(", rng):
        m = re.match(r"in ([\[(])([^,]+), ([^\])]+)([\])])", rng)
        lo, hi = float(m.group(2)), float(m.group(3))
        values = [lo if m.group(1) == "[" else math.nextafter(lo, math.inf),
                  hi if m.group(4) == "]" else math.nextafter(hi, -math.inf)]
    elif name == "cell.r_outer":  # > cell.r_inner + particles.d_max (8 + 1.1)
        values = [math.nextafter(8.0 + 1.1, math.inf), DBL_MAX]
    elif name == "cell.height":  # 0 or > particles.d_max
        values = [0.0, math.nextafter(1.1, math.inf), DBL_MAX]
    elif name == "particles.d_max":  # >= particles.d_min (0.9)
        values = [0.9, DBL_MAX]
    elif name == "output.profile_dt":  # >= 0 and <= output.profile_window (0.01 here)
        values = [0.0, 0.01]
    else:
        raise SystemExit("bad-input-sweep: no extremes for %s (range '%s'): teach the script" % (name, rng))
    return [fmt(v) for v in values] + ["1e308"]


def cases(keys, quick, only):
    out = []
    for name, unit, rng in keys:
        if only and name not in only:
            continue
        values = extremes(name, unit, rng)
        if values is None:
            continue
        if quick:
            values = values[-2:]
        for value in dict.fromkeys(values):
            for mode, glued in (COMBOS[:2] if quick else COMBOS):
                settings = BASE + (["cell.geometry=periodic"] if mode == "periodic" else
                                   ["bottom.mode=" + mode, "top.glued=%d" % glued])
                out.append((name, value, mode, glued, settings + ["%s=%s" % (name, value)]))
    return out


def finite_problems(path, allow_nan_y_bins_above=None):
    """Non-finite numbers in the float datasets and attributes of an HDF5 file."""
    problems = []
    with h5py.File(path, "r") as f:
        objects = []
        f.visititems(lambda n, o: objects.append((n, o)))
        for n, o in [("/", f)] + objects:
            for a, v in o.attrs.items():
                arr = np.asarray(v)
                if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
                    problems.append("%s: attribute %s = %s" % (path, n + "@" + a, v))
            if not isinstance(o, h5py.Dataset) or o.dtype.kind != "f" or o.size == 0:
                continue
            data = o[()]
            bad = ~np.isfinite(data)
            if n == "profiles/y_nu" and allow_nan_y_bins_above is not None and data.ndim == 2:
                edges = f["profiles/y_edges"][()]
                documented = np.isnan(data) & (edges[1:][None, :] <= allow_nan_y_bins_above + 1e-9)
                bad &= ~documented
            if n in ("profiles/y_vtheta_scaled", "profiles/r_vtheta_scaled") and f.attrs.get("top_omega") == 0:
                bad &= ~np.isnan(data)  # v_theta / (Omega_top rho) is NaN when Omega_top = 0
            if bad.any():
                where = np.argwhere(bad)[0]
                problems.append("%s: /%s has %d non-finite values (first at %s: %r)" %
                                (path, n, int(bad.sum()), tuple(int(i) for i in where), data[tuple(where)]))
    return problems


def highest_bottom(run_file, settings):
    """The bottom wall's highest position in the run (where /profiles/y_nu may be NaN below it)."""
    conf = dict(s.split("=", 1) for s in settings)
    mode = conf.get("bottom.mode", "fixed")
    if mode == "oscillating":
        return float(conf.get("bottom.amplitude", 1.0))
    if mode == "stress":
        with h5py.File(run_file, "r") as f:
            yb = f["controller/yb"][()] if "controller/yb" in f else np.array([])
        return float(np.max(yb)) if yb.size and np.all(np.isfinite(yb)) else 0.0
    return 0.0


def run_case(binary, work, index, case, cap):
    name, value, mode, glued, settings = case
    out = os.path.join(work, "case-%05d" % index)
    cmd = [binary, "run", ""]
    for s in settings:
        cmd += ["--set", s]
    cmd += ["--out", out]
    env = dict(os.environ, SHEARCELL_NO_FSYNC="1")
    start = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    stopped = False
    try:
        stdout, stderr = p.communicate(timeout=cap)
    except subprocess.TimeoutExpired:
        stopped = True
        p.send_signal(signal.SIGTERM)
        try:
            stdout, stderr = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            stdout, stderr = p.communicate()
            return dict(case=case, status="hang", seconds=time.monotonic() - start,
                        failure="no answer to SIGTERM within 30 s", message=stderr.strip()[-300:])
    seconds = time.monotonic() - start
    status = p.returncode
    message = stderr.strip().splitlines()[-1] if stderr.strip() else ""
    result = dict(case=case, status=status, seconds=seconds, message=message, failure=None, stopped=stopped)
    if status < 0:
        result["failure"] = "killed by signal %d" % -status
    elif status in (1, 4):
        result["failure"] = "exit %d: %s" % (status, message)
    elif status == 2 and not message:
        result["failure"] = "exit 2 without a message"
    elif status in (0, 3, 75):
        problems = []
        run_file = os.path.join(out, "run.h5")
        if not os.path.exists(run_file):
            problems.append("no run.h5")
        else:
            problems += finite_problems(run_file, highest_bottom(run_file, settings))
        ckpt_dir = os.path.join(out, "checkpoints")
        ckpts = sorted(f for f in os.listdir(ckpt_dir) if f.endswith(".h5")) if os.path.isdir(ckpt_dir) else []
        if not ckpts:
            problems.append("no checkpoint")
        else:
            problems += finite_problems(os.path.join(ckpt_dir, ckpts[-1]))
        if problems:
            result["failure"] = "; ".join(problems[:3])
    elif status != 2:
        result["failure"] = "exit %d: %s" % (status, message)
    shutil.rmtree(out, ignore_errors=True)
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin", "shearcell"))
    ap.add_argument("--cap", type=float, default=5.0, help="wall-clock seconds before SIGTERM (default 5)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="the two largest values per key, fixed bottom, glued 0/100")
    ap.add_argument("--keys", default="", help="comma list of keys (default: every numeric key)")
    ap.add_argument("--list", action="store_true", help="print the cases and exit")
    args = ap.parse_args()
    only = set(k for k in args.keys.split(",") if k)
    todo = cases(read_keys(args.bin), args.quick, only)
    if args.list:
        for c in todo:
            print(" ".join("--set " + s for s in c[4]))
        return 0
    work = tempfile.mkdtemp(prefix="shearcell-sweep-", dir=os.environ.get("TMPDIR", "/tmp"))
    results = []
    t0 = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_case, args.bin, work, k, c, args.cap) for k, c in enumerate(todo)]
        for k, fut in enumerate(concurrent.futures.as_completed(futures)):
            r = fut.result()
            results.append(r)
            if r["failure"]:
                name, value, mode, glued, _ = r["case"]
                print("FAIL %s = %s (%s, glued %d): %s" % (name, value, mode, glued, r["failure"]), flush=True)
    shutil.rmtree(work, ignore_errors=True)
    statuses = {}
    for r in results:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    failures = [r for r in results if r["failure"]]
    keys = len(set(r["case"][0] for r in results))
    print("bad-input sweep: %d cases (%d keys), %.0f s wall clock; exit statuses: %s; stopped by SIGTERM: %d; "
          "failures: %d" % (len(results), keys, time.monotonic() - t0,
                            ", ".join("%s: %d" % (s, n) for s, n in sorted(statuses.items(), key=lambda x: str(x[0]))),
                            sum(1 for r in results if r.get("stopped")), len(failures)))
    stopped = {}
    for r in results:
        if r["status"] == 3:
            head = r["message"].split("simulation stopped: ", 1)[-1].split(":", 1)[0]
            stopped[head] = stopped.get(head, 0) + 1
    if stopped:
        print("exit 3 (the simulation cannot go on): " + ", ".join("%s: %d" % kv for kv in sorted(stopped.items())))
    slowest = max(results, key=lambda r: r["seconds"]) if results else None
    if slowest:
        print("slowest case: %s = %s (%s, glued %d), %.1f s, exit %s" %
              (slowest["case"][0], slowest["case"][1], slowest["case"][2], slowest["case"][3], slowest["seconds"],
               slowest["status"]))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
