#!/usr/bin/python3
"""Properties of recipes/cost.py and of the workflow's sizing (docs/cost.md), run by
tests/test_recipes.cpp:

  check_cost.py --bindir DIR --work DIR             the table, predictions, refresh, segments
  check_cost.py --bindir DIR --work DIR --self RESULTS
        a table refreshed from the finished runs in RESULTS (one scale's) predicts those runs
        (collisions, CPU, disk) within rounding, per recipe

Prints `check_cost: ok` last; a failed property is an AssertionError naming it.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COST = os.path.join(ROOT, "recipes", "cost.py")
sys.path.insert(0, os.path.join(ROOT, "recipes"))
import cost  # noqa: E402
import registry  # noqa: E402


def run(args, cwd, ok=True):
    p = subprocess.run([sys.executable, COST, *args], cwd=cwd, stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    if ok:
        assert p.returncode == 0, f"cost.py {' '.join(args)}: exit {p.returncode}\n{p.stderr}"
    return p


def close(a, b, rel=1e-9, what=""):
    assert math.isclose(a, b, rel_tol=rel, abs_tol=1e-12), f"{what}: {a} != {b}"


def one_error_line(args, cwd, *words):
    p = run(args, cwd, ok=False)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, f"cost.py {' '.join(args)}: exit {p.returncode}, expected 2"
    assert len(lines) == 1, f"cost.py {' '.join(args)}: {len(lines)} error lines:\n{p.stderr}"
    for w in words:
        assert w in lines[0], f"cost.py {' '.join(args)}: {w!r} not in {lines[0]!r}"
    assert p.stdout == "", p.stdout


def check_bad_inputs(work, bindir):
    b = ["--bindir", bindir]
    one_error_line(["--scale", "huge", *b], work, "--scale huge", "smoke, quick, paper")
    one_error_line(["--scale", "smoke", "--probe", "2", *b], work, "--probe 2")
    one_error_line(["--scale", "smoke", "--rates", "missing.tsv", *b], work, "missing.tsv")
    one_error_line(["--frobnicate", *b], work, "--frobnicate")
    one_error_line(["--refresh", "no/such/dir", "--rates", "x.tsv", *b], work, "no/such/dir")
    with open(cost.RATES_FILE) as f:
        good = f.read().splitlines()
    header = next(i for i, line in enumerate(good) if line.startswith("scene\t"))
    for name, lines, words in (
            ("bad-header.tsv", good[:header] + ["scene\tini"] + good[header + 1:], ["line", "header"]),
            ("bad-number.tsv", good[:header + 1] + [good[header + 1].replace("\t2000\t", "\tmany\t", 1)]
             + good[header + 2:], ["line", "many"]),
            ("short-row.tsv", good[:header + 1] + ["gb-a\tgb/a.ini"] + good[header + 2:], ["line", "cells"])):
        path = os.path.join(work, name)
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        one_error_line(["--scale", "smoke", "--rates", path, *b], work, name, *words)


def check_sums(work, bindir, scale, rates=cost.RATES_FILE, max_runtime=None):
    """A recipe's prediction is the sum over its simulations; `all` over every simulation once;
    a job's segments add up to it, end at its duration, and each fits the longest job."""
    extra = ["--max-runtime", str(max_runtime)] if max_runtime else []
    d = json.loads(run(["--scale", scale, "--json", "--bindir", bindir, "--rates", rates, *extra], work).stdout)
    jobs = d["jobs"]
    R = registry.Registry(scale, results=os.path.join(work, "results"), bindir=bindir)
    assert set(jobs) == set(R.scenes), "the jobs are the scale's scenes"
    for label, r in list(d["recipes"].items()) + [("all", d["total"])]:
        for k in ("collisions", "cpu_h", "bytes"):
            close(r[k], sum(jobs[s][k] for s in r["jobs"]), what=f"{scale} {label} {k}")
    assert sorted(d["total"]["jobs"]) == sorted(jobs)
    n_segments = 0
    for sid, j in jobs.items():
        segs = j["segments"]
        n_segments = max(n_segments, len(segs))
        close(sum(g["cpu_h"] for g in segs), j["cpu_h"], 1e-6, f"{sid}: segments' CPU")
        assert abs(segs[-1]["until"] - j["duration"]) <= 1e-9 * j["duration"], f"{sid}: last segment"
        assert all(a["until"] < b["until"] for a, b in zip(segs, segs[1:])), f"{sid}: segment order"
        assert all(0 < g["runtime_min"] <= d["max_runtime_min"] for g in segs), f"{sid}: runtime"
        assert j["collisions"] >= 0 and j["cpu_h"] >= 0 and j["bytes"] >= 0 and j["mem_mb"] > 0
        # The disk counts the wall log only for a run that logs some wall (the rows' runs logged all).
        assert j["log_walls"] == R.walls_read(R.scenes[sid]), f"{sid}: log_walls"
        if j["log_walls"] == "none":
            assert j["bytes"] <= j["bytes_all_walls"], f"{sid}: a run logging no wall has less disk"
        else:
            close(j["bytes"], j["bytes_all_walls"], what=f"{sid}: disk with its walls (an upper bound)")
    return d, n_segments


def synthetic_run(work, bindir):
    """A results directory with one run of smoke gb-a made of two processes (run, resume), as
    their run.log lines say, and a run.h5 that is not HDF5 (so only run.log and its size count)."""
    R = registry.Registry("smoke", results=os.path.join(work, "results"), bindir=bindir)
    s = R.scenes["gb-a"]
    d = os.path.join(work, "synthetic", "results", "smoke", "runs", "gb-a")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "request"), "w") as f:
        f.write(s.request_hash() + "\n")
    with open(os.path.join(d, "run.h5"), "wb") as f:
        f.write(b"x" * 123456)
    head = ("2026-12-22T10:00:00Z shearcell: start ({}) shearcell 0.2.0, configuration 0123 (FNV-1a), N = 2000, "
            "couette R_i = 8, R_o = 12, H = 10.54 <d>, nu = 0.4, top 10 rad/s with 100 glued, bottom fixed; t = {} -> {} s")
    end = ("2026-12-22T10:00:09Z shearcell: end at t = {} s: {} events, {} collisions, wall 9 s, CPU {} s, "
           "1e+05 events/s, 0.1 MB written (run.h5 0.12 MB){}")
    with open(os.path.join(d, "run.log"), "w") as f:
        f.write(head.format("run", 0, 0.1) + "\n")
        f.write("2026-12-22T10:00:05Z shearcell: t = 0.05 / 0.1 s, 1e+05 events/s, ETA 5 s, E* = 0.1, run.h5 0.1 MB\n")
        f.write(end.format(0.1, 1000, 900, 0.5, "") + "\n")
        f.write(head.format("resume", 0.1, 0.2) + "\n")
        f.write(end.format(0.2, 1200, 1100, 0.7, ", peak memory 40 MB") + "\n")
    return os.path.dirname(os.path.dirname(d)), s


def check_refresh(work, bindir):
    """Refreshing from the synthetic run gives the row its lines say, and predicting that scene
    for the measured time gives the run back; a scene without a row is estimated from it at equal
    strain, marked."""
    results, s = synthetic_run(work, bindir)
    table = os.path.join(work, "synthetic.tsv")
    p = run(["--refresh", results, "--rates", table, "--bindir", bindir], work)
    assert "1 runs measured" in p.stderr, p.stderr
    t = cost.Rates.load(table)
    assert set(t.rows) == {"gb-a"}, t.rows
    r = t.rows["gb-a"]
    close(r.t, 0.2, what="t")
    close(r.collisions, 2000, what="collisions: both processes' end lines")
    for f, x in zip(cost.FRACTIONS, r.curve):
        assert abs(x - 2000 * f) <= 0.5, f"the curve from run.log alone, a straight line: {x} at {f}"
    close(r.cpu_us, (0.5 + 0.7) / 2000 * 1e6, 1e-3, "CPU per collision")
    close(r.bytes_coll * 2000, 123456, 1e-3, "run.h5 bytes")
    close(r.peak_mb, 40, what="peak memory")
    assert r.request == s.request_hash() and r.ini == "gb/a.ini" and r.N == 2000 and r.V == 10
    d = json.loads(run(["--scale", "smoke", "--json", "--rates", table, "--bindir", bindir], work).stdout)
    j = d["jobs"]["gb-a"]
    close(j["collisions"], 2000, 1e-3, "predicted collisions at the measured time")
    close(j["cpu_h"] * 3600, 1.2, 1e-3, "predicted CPU at the measured time")
    close(j["bytes"], 123456, 1e-3, "predicted disk at the measured time")
    assert j["basis"] == "measured" and j["note"] == "=", j
    assert j["mem_mb"] == 200, f"memory: 2 x 40 MB + 100 MB, to 100 MB: {j['mem_mb']}"
    R = registry.Registry("smoke", results=os.path.join(work, "results"), bindir=bindir)
    v5 = R.scenes["gb-a_V5"]
    e = d["jobs"]["gb-a_V5"]
    assert e["basis"] == "estimated" and e["row"] == "gb-a" and e["note"].startswith("~gb-a"), e
    close(e["collisions"], 2000 / 0.2 * v5.duration * v5.V / 10, 1e-3, "estimate at equal strain")
    check_sums(work, bindir, "smoke", rates=table)
    # A row measured for another configuration of its scene is not its measurement any more,
    # only the estimate of last resort (said so), so that an edited INI breaks nothing.
    with open(table) as f:
        text = f.read()
    stale = os.path.join(work, "stale.tsv")
    with open(stale, "w") as f:
        f.write(text.replace(s.request_hash(), "0000000000000000"))
    d = json.loads(run(["--scale", "smoke", "--json", "--rates", stale, "--bindir", bindir], work).stdout)
    assert d["stale_rows"] == ["gb-a"], d["stale_rows"]
    j = d["jobs"]["gb-a"]
    assert j["basis"] == "estimated" and j["note"] == "~gb-a (stale)", j
    assert "stale: 1 rows" in run(["--scale", "smoke", "--rates", stale, "--bindir", bindir], work).stdout
    # An extrapolation far past the measured time is marked with its factor.
    d = json.loads(run(["--scale", "paper", "--json", "--rates", table, "--bindir", bindir], work).stdout)
    j = d["jobs"]["gb-a"]
    assert j["basis"] == "extrapolated" and j["note"] == f"x{j['duration'] / 0.2:.3g}", j
    return table


def check_snakefile(work, bindir, table):
    """`snakemake ... cost=1` prints what cost.py prints and runs nothing."""
    cmd = ["snakemake", "-s", os.path.join(ROOT, "recipes", "Snakefile"), "-n", "--config", "scale=smoke",
           f"bindir={bindir}", "cost=1", f"rates={table}"]
    p = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, p.stderr
    mine = run(["--scale", "smoke", "--rates", table, "--bindir", bindir], work).stdout
    assert p.stdout == mine, f"snakemake cost=1:\n{p.stdout}\ncost.py:\n{mine}"
    assert not os.path.exists(os.path.join(work, "results", "smoke", "runs")), "cost=1 ran something"


def check_segments(work, bindir, table):
    """A simulation predicted longer than a job may take runs as resumed segments, one job each,
    each within the limit; the run is the same run continued."""
    slow = os.path.join(work, "slow.tsv")
    t = cost.Rates.load(table)
    t.rows["gb-a"].cpu_us *= 3e5      # gb-a's 0.2 s "take" 100 CPU hours
    t.save(slow)
    d, n = check_sums(work, bindir, "smoke", rates=slow, max_runtime=1440)
    j = d["jobs"]["gb-a"]
    assert len(j["segments"]) == math.ceil(j["cpu_h"] * 60 * cost.RUNTIME_FACTOR
                                           / (1440 - cost.RUNTIME_MARGIN)), j
    # the smoke gb-a with a 2-hour limit: segments, run by the workflow
    d, n = check_sums(work, bindir, "smoke", rates=slow, max_runtime=120 * 60)
    segs = d["jobs"]["gb-a"]["segments"]
    assert len(segs) > 1, segs
    wf = os.path.join(work, "segments")
    os.makedirs(wf, exist_ok=True)
    cmd = ["snakemake", "-s", os.path.join(ROOT, "recipes", "Snakefile"), "-j1",
           "results/smoke/runs/gb-a/info.json", "--config", "scale=smoke", f"bindir={bindir}",
           f"rates={slow}", f"max_runtime={120 * 60}"]
    p = subprocess.run(cmd, cwd=wf, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert p.returncode == 0, p.stdout
    assert p.stdout.count("rule simulate_segment:") == len(segs) - 1, p.stdout
    for k in range(1, len(segs)):
        assert os.path.exists(os.path.join(wf, "results/smoke/runs/gb-a", f"segment-{k}.json"))
    with open(os.path.join(wf, "results/smoke/runs/gb-a/simulate.log")) as f:
        log = f.read()
    assert log.count("new run") == 1 and log.count("resuming") == len(segs) - 1, log
    with open(os.path.join(wf, "results/smoke/runs/gb-a/info.json")) as f:
        info = json.load(f)
    text = json.dumps(info)
    assert "0.2" in text, info
    # done: a second invocation has nothing to do, even with a table that plans no segments
    p = subprocess.run(cmd[:-2] + [f"rates={table}"], cwd=wf, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    assert p.returncode == 0 and "Nothing to be done" in p.stdout, p.stdout


def check_self(work, bindir, results):
    """Refresh from RESULTS, then predict the same scale: each recipe's runs come back."""
    scale = os.path.basename(os.path.normpath(results))
    table = os.path.join(work, f"self-{scale}.tsv")
    if os.path.exists(table):
        os.remove(table)
    run(["--refresh", results, "--rates", table, "--bindir", bindir], work)
    d = json.loads(run(["--scale", scale, "--compare", results, "--json", "--rates", table,
                        "--bindir", bindir], work).stdout)
    for label, r in d["recipes"].items():
        assert r["finished"] == r["jobs"], f"{label}: {r['finished']} of {r['jobs']} runs finished"
        for k in ("collisions", "bytes"):
            close(r["predicted"][k], r["measured"][k], 2e-3, f"{label} {k}")
        # CPU comes from a least-squares model over all the runs (c0 + a_ini C + beta N t, fit_cpu),
        # so a run's own CPU returns only to the fit's residual (1 % seen for mu0.45's 0.13-s runs).
        close(r["predicted"]["cpu_h"], r["measured"]["cpu_h"], 0.05, f"{label} cpu_h")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bindir", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--self", dest="results")
    a = ap.parse_args()
    bindir = os.path.abspath(a.bindir)
    work = os.path.abspath(a.work)
    if a.results:
        os.makedirs(work, exist_ok=True)
        check_self(work, bindir, os.path.abspath(a.results))
    else:
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        check_bad_inputs(work, bindir)
        check_sums(work, bindir, "paper")
        check_sums(work, bindir, "quick")
        table = check_refresh(work, bindir)
        check_snakefile(work, bindir, table)
        check_segments(work, bindir, table)
    print("check_cost: ok")


if __name__ == "__main__":
    main()
