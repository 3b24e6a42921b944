#!/usr/bin/python3
"""Run time against statistical and approximation error (docs/performance.md, "Run time against
error").

Runs the `shearcell` program and reports, as Markdown tables on stdout:

  Z      periodic elastic box, N = 2048, phi = 0.40: the compressibility factor Z from the pair
         collision rate of /series (Z - 1 = Gamma sigma sqrt(pi m / kT) / (3 N), the collision
         form of the virial for monodisperse hard spheres; `shearcell info` gives the virial's Z
         over the same run for comparison);
  sigma  typical Couette cell (default configuration): the mean normal stress on the bottom wall,
         from the wall log binned per T_w/10 (`shearcell-analyze stress --wall bottom --sensors
         wall`), and the scaled energy of /series;
  tol    the Couette cell with the oscillating bottom at run.root_tolerance 1e-6, 1e-9, 1e-12,
         1e-14: CPU time and the change of the mean bottom stress and energy against 1e-14 next
         to their statistical errors.

Statistical errors are blocking (Flyvbjerg-Petersen) errors of the per-interval series, with the
same rule as analysis/energy_analysis.cpp (blocking_error): pairs are averaged repeatedly, the
error is the largest sqrt(var / (n - 1)) over the levels that keep at least 16 blocks. For Z and
sigma the error is computed on prefixes T = T_max / 2^k of one run, fitted by err = A / sqrt(T)
on the three longest (beyond the correlation time; the free log-log slope is printed to show
whether it is), and turned into the simulated time and the CPU (and wall) seconds
for a 1 % relative error: T_1% = (A / (0.01 |mean|))^2.

  bench/error_vs_time.py                      # everything, ~4 CPU minutes
  bench/error_vs_time.py --only Z,sigma --scale 0.5
  bench/error_vs_time.py --self-test          # blocking on AR(1) data + against the C++ rule

Environment: SHEARCELL, SHEARCELL_ANALYZE (default build/bin/...), KEEP=1 keeps the run
directories. Rates are per CPU second (user + system) of the timed `shearcell resume`, which a
shared machine disturbs less than the wall clock; both are reported.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("SHEARCELL", os.path.join(ROOT, "build", "bin", "shearcell"))
ANALYZE = os.environ.get("SHEARCELL_ANALYZE", os.path.join(ROOT, "build", "bin", "shearcell-analyze"))
T_W = 2 * math.pi / 230.0  # period of the oscillating bottom (default bottom.angular_frequency)
PERIODIC = ["cell.geometry=periodic", "particles.d_min=1", "particles.d_max=1", "particles.epsilon=1",
            "particles.mu=0", "particles.n=2048", "cell.nu=0.40"]


def fail(msg, code=2):
    print(f"error_vs_time.py: {msg}", file=sys.stderr)
    sys.exit(code)


# --- blocking ---------------------------------------------------------------------------------

def blocking_levels(x):
    """(n_blocks, sqrt(var / (n - 1))) per level, as analysis/energy_analysis.cpp."""
    b = np.asarray(x, dtype=float)
    levels = []
    first = True
    while len(b) >= 16 or first:
        first = False
        n = len(b)
        if n < 2:
            break
        mean = b.mean()
        var = ((b - mean) ** 2).mean()
        levels.append((n, math.sqrt(var / (n - 1.0))))
        m = n // 2
        b = 0.5 * (b[0:2 * m:2] + b[1:2 * m:2])
    return levels


def blocking_error(x):
    levels = blocking_levels(x)
    return max(e for _, e in levels) if levels else 0.0


def self_test(run_dir=None):
    """AR(1) x_k = phi x_{k-1} + g_k: var = 1/(1-phi^2), integrated autocorrelation time
    tau = (1+phi)/(2(1-phi)) samples, error of the mean sqrt(var 2 tau / n)."""
    rng = np.random.default_rng(20240611)
    n = 1 << 17
    ok = True
    for phi in (0.0, 0.5, 0.9, 0.97):
        g = rng.standard_normal(n)
        x = np.empty(n)
        y = 0.0
        for k in range(n):
            y = phi * y + g[k]
            x[k] = y
        tau = (1 + phi) / (2 * (1 - phi))
        expected = math.sqrt(1 / (1 - phi * phi) * 2 * tau / n)
        got = blocking_error(x)
        naive = x.std() / math.sqrt(n - 1)
        good = abs(got - expected) <= 0.25 * expected
        ok &= good
        print(f"AR(1) phi={phi}: tau_int={tau:.2f} expected {expected:.4g}, blocking {got:.4g} "
              f"(naive {naive:.4g}) {'ok' if good else 'FAIL'}")
    if run_dir:
        ok &= check_against_cpp(run_dir)
    print("self-test", "passed" if ok else "FAILED")
    return ok


def check_against_cpp(run_dir):
    """The steady level of the scaled energy over the whole series, here and in
    `shearcell-analyze energy --steady-fraction 1` (the C++ blocking_error)."""
    out = subprocess.run([ANALYZE, "energy", os.path.join(run_dir, "run.h5"), "--steady-fraction", "1",
                          "--summary", "json"], check=True, capture_output=True, text=True).stdout
    cpp = json.loads(out)
    with h5py.File(os.path.join(run_dir, "run.h5"), "r") as f:
        t = np.asarray(f["series/t"])
        e = np.asarray(f["series/scaled_energy"])
    t_from = t[-1] - 1.0 * (t[-1] - t[0])
    tail = e[np.searchsorted(t, t_from, side="left"):]
    mine = blocking_error(tail)
    rel = abs(mine - cpp["steady_error"]) / cpp["steady_error"]
    good = len(tail) == cpp["samples"] and rel < 1e-9
    print(f"blocking vs C++ on {run_dir}: {len(tail)} samples, python {mine:.12g}, C++ "
          f"{cpp['steady_error']:.12g}, relative difference {rel:.1e} {'ok' if good else 'FAIL'}")
    return good


# --- running ----------------------------------------------------------------------------------

def sets(keys):
    out = []
    for k in keys:
        out += ["--set", k]
    return out


def timed(cmd, log):
    """Runs cmd under /usr/bin/time; returns (cpu seconds, wall seconds)."""
    tfile = log + ".time"
    with open(log, "w") as lf:
        r = subprocess.run(["/usr/bin/time", "-f", "%U %S %e", "-o", tfile] + cmd, stdout=lf, stderr=lf)
    if r.returncode != 0:
        with open(log) as lf:
            tail = lf.read()[-500:]
        fail(f"{' '.join(cmd)} failed (exit {r.returncode}):\n{tail}", 3)
    with open(tfile) as tf:
        u, s, e = (float(v) for v in tf.read().split()[-3:])
    return u + s, e


def run_scene(work, name, keys, warm, duration):
    """Warm-up `shearcell run` for `warm` s, then the timed `resume --until warm + duration`."""
    d = os.path.join(work, name)
    shutil.rmtree(d, ignore_errors=True)
    timed([BIN, "run", ""] + sets(keys) + ["--set", f"run.duration={warm!r}", "--out", d], d + ".warm.log")
    c0 = info(d)["collisions"]
    cpu, wall = timed([BIN, "resume", d, "--until", repr(warm + duration)], d + ".log")
    return d, cpu, wall, info(d)["collisions"] - c0


def info(d):
    return json.loads(subprocess.run([BIN, "info", d, "--json"], check=True, capture_output=True, text=True).stdout)


def series(d, t_from):
    with h5py.File(os.path.join(d, "run.h5"), "r") as f:
        s = {k: np.asarray(f["series"][k]) for k in ("t", "ke_trans", "scaled_energy", "collisions_pp")}
    keep = s["t"] >= t_from * (1 - 1e-12)
    return {k: v[keep] for k, v in s.items()}


def bottom_stress(d, t_from, work, dt=None):
    out = os.path.join(work, os.path.basename(d) + ".stress.h5")
    extra = ["--dt", repr(dt)] if dt else []
    subprocess.run([ANALYZE, "stress", os.path.join(d, "run.h5"), "--wall", "bottom", "--sensors", "wall",
                    "--from", repr(t_from), "--out", out, "--summary", "json"] + extra, check=True,
                   capture_output=True, text=True)
    with h5py.File(out, "r") as f:
        return np.asarray(f["stress/t"]), np.asarray(f["stress/sigma_n"])[0]


# --- error against time -----------------------------------------------------------------------

def error_table(name, x, dt, cpu_per_s, wall_per_s, unit=""):
    """Prefixes T_max / 2^k of the per-interval series x (interval dt): mean, blocking error,
    and the fit err = A / sqrt(T)."""
    rows = []
    n = len(x)
    for k in range(5):
        m = n >> k
        if m < 64:
            break
        part = x[:m]
        T = m * dt
        rows.append((T, part.mean(), blocking_error(part), cpu_per_s * T, wall_per_s * T))
    rows.reverse()
    # Fit on the three longest prefixes (T >= T_max / 4: beyond the correlation time if any are).
    T = np.array([r[0] for r in rows])[-3:]
    err = np.array([r[2] for r in rows])[-3:]
    A = math.exp(np.mean(np.log(err) + 0.5 * np.log(T)))          # slope fixed at -1/2
    slope = np.polyfit(np.log(T), np.log(err), 1)[0] if len(T) > 1 else float("nan")
    mean = rows[-1][1]
    t1 = (A / (0.01 * abs(mean))) ** 2
    print(f"\n{name}{unit}: blocking error against simulated time T (prefixes of one run)\n")
    print("| T (s) | CPU s | mean | blocking error | relative error | A / sqrt(T) |")
    print("|---|---|---|---|---|---|")
    for T_, mu, e, c, _ in rows:
        print(f"| {T_:.3g} | {c:.3g} | {mu:.6g} | {e:.3g} | {e / abs(mu):.2e} | {A / math.sqrt(T_):.3g} |")
    print(f"\nfit (T >= T_max/4): error = {A:.3g} / sqrt(T / s) (free log-log slope {slope:.2f}); 1 % relative error at "
          f"T = {t1:.3g} s simulated = {cpu_per_s * t1:.3g} CPU s = {wall_per_s * t1:.3g} wall s "
          f"({cpu_per_s:.3g} CPU s per simulated s)")
    return {"A": A, "slope": slope, "mean": mean, "T_1pct": t1, "cpu_1pct": cpu_per_s * t1,
            "wall_1pct": wall_per_s * t1, "cpu_per_s": cpu_per_s}


def do_Z(work, scale):
    warm, T = 0.5, 16.0 * scale
    d, cpu, wall, _ = run_scene(work, "periodic", PERIODIC, warm, T)
    s = series(d, warm)
    t, ke, c = s["t"], s["ke_trans"], s["collisions_pp"].astype(float)
    n_part = 2048
    m = math.pi / 6.0  # sphere mass at d = 1, rho_s = 1
    dt = np.diff(t)
    kT = 2.0 * 0.5 * (ke[1:] + ke[:-1]) / (3.0 * n_part)
    z = 1.0 + np.diff(c) / dt * np.sqrt(math.pi * m / kT) / (3.0 * n_part)
    i = info(d)
    print(f"\nperiodic N=2048 phi=0.40: {len(z)} intervals of {dt.mean():.4g} s; Z from collisions "
          f"{z.mean():.5f}, from the virial (shearcell info, whole run) {i.get('compressibility', float('nan')):.5f}; "
          f"{i['collisions']} collisions, CPU {cpu:.1f} s for {T} s simulated")
    return error_table("Z (periodic, N = 2048, phi = 0.40)", z, dt.mean(), cpu / T, wall / T)


def do_sigma(work, scale):
    warm, T = 2.0, 16.0 * scale
    d, cpu, wall, _ = run_scene(work, "couette", [], warm, T)
    t, sig = bottom_stress(d, warm, work)
    dt = t[1] - t[0]
    out = {"sigma": error_table("mean bottom-wall sigma_n (Couette cell, default)", sig, dt, cpu / T, wall / T)}
    s = series(d, warm)
    e = s["scaled_energy"]
    out["energy"] = error_table("scaled energy (Couette cell, default)", e, np.diff(s["t"]).mean(), cpu / T, wall / T)
    if not check_against_cpp(d):
        fail("the python blocking differs from the C++ one", 3)
    return out


def do_tol(work, scale):
    warm, T = 1.0, 8.0 * scale
    res = {}
    for tol in ("1e-6", "1e-9", "1e-12", "1e-14"):
        d, cpu, wall, coll = run_scene(work, f"osc{tol}", ["bottom.mode=oscillating", f"run.root_tolerance={tol}"],
                                       warm, T)
        # One stress window per period of the wall: the periodic part of the stress averages out
        # in each value, and blocking sees only the fluctuations.
        t, sig = bottom_stress(d, warm, work, dt=T_W)
        e = series(d, warm)["scaled_energy"]
        res[tol] = dict(cpu=cpu, wall=wall, sigma=sig.mean(), sigma_err=blocking_error(sig), energy=e.mean(),
                        energy_err=blocking_error(e), collisions=coll)
    ref = res["1e-14"]
    print(f"\noscillating bottom, warm-up {warm} s, timed {T} s simulated (stress per period T_w); change "
          f"against 1e-14 with the combined statistical error sqrt(err^2 + err_ref^2)\n")
    print("| root_tolerance | CPU s | collisions/CPU s | <sigma_n> bottom | change | energy | change |")
    print("|---|---|---|---|---|---|---|")
    for tol, r in res.items():
        ds = r["sigma"] - ref["sigma"]
        de = r["energy"] - ref["energy"]
        cs = math.hypot(r["sigma_err"], ref["sigma_err"])
        ce = math.hypot(r["energy_err"], ref["energy_err"])
        print(f"| {tol} | {r['cpu']:.2f} | {r['collisions'] / r['cpu']:.3g} | {r['sigma']:.4g} ± {r['sigma_err']:.2g} | "
              f"{ds:+.2g} ± {cs:.2g} | {r['energy']:.5g} ± {r['energy_err']:.2g} | {de:+.2g} ± {ce:.2g} |")
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="Z,sigma,tol", help="comma list of Z, sigma, tol")
    ap.add_argument("--scale", type=float, default=1.0, help="factor on every timed duration")
    ap.add_argument("--self-test", action="store_true", help="check the blocking error and exit")
    ap.add_argument("--run", help="with --self-test: also compare with the C++ rule on this run directory")
    a = ap.parse_args()
    if a.self_test:
        sys.exit(0 if self_test(a.run) else 1)
    if not (a.scale > 0 and math.isfinite(a.scale)):
        fail(f"--scale {a.scale}: must be a positive number")
    parts = a.only.split(",")
    for p in parts:
        if p not in ("Z", "sigma", "tol"):
            fail(f"--only: unknown part '{p}' (valid: Z, sigma, tol)")
    for exe in (BIN, ANALYZE):
        if not os.access(exe, os.X_OK):
            fail(f"{exe} is not an executable (build first, or set SHEARCELL / SHEARCELL_ANALYZE)")
    if not os.access("/usr/bin/time", os.X_OK):
        fail("needs /usr/bin/time (Debian package time)")
    os.environ["SHEARCELL_NO_FSYNC"] = "1"
    work = tempfile.mkdtemp(prefix="shearcell-error.")
    try:
        results = {}
        if "Z" in parts:
            results["Z"] = do_Z(work, a.scale)
        if "sigma" in parts:
            results.update(do_sigma(work, a.scale))
        if "tol" in parts:
            results["tol"] = do_tol(work, a.scale)
        print("\n" + json.dumps(results, default=float))
    finally:
        if os.environ.get("KEEP") == "1":
            print(f"run directories kept in {work}", file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
