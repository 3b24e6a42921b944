#!/usr/bin/python3
"""The wall log under other HDF5 codecs: bytes per logged collision and read rates, measured.

    /usr/bin/python3 bench/wall_log_codecs.py RUN_DIR [--analyze build/bin/shearcell-analyze] [--repeat 3]

Copies RUN_DIR/run.h5 once per codec with h5repack (hdf5-tools), every /log/walls column through
that codec (Fletcher-32 after it, as the writer has it), and prints one table: the log's bytes per
record on disk (each column's and all), the time to read every column with h5py, and the CPU time
of `shearcell-analyze stress FILE --wall bottom` (the C++ reader, which finds the plugins through
HDF5's plugin path), as records per second of the whole log. Every copy is checked to hold the
same values bit for bit as the original. The codecs beyond deflate come from Debian's
hdf5-filter-plugin (lz4, bz2) and hdf5-filter-plugin-blosc-serial (Blosc: byte or bit shuffle
with LZ4 or Zstd); a codec whose plugin is missing is reported as such. docs/run-file.md and
docs/journal/wall-log-compaction.md have the results.
"""
import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

# name -> the h5repack filters of every column, in order (Fletcher-32 is added last); None: the
# file as the writer made it.
CODECS = {
    "as written (shuffle + deflate 1 on t, pid, wall, glued, vb; the rest raw)": None,
    "shuffle + deflate 1, every column": ["SHUF", "GZIP=1"],
    "shuffle + deflate 6, every column": ["SHUF", "GZIP=6"],
    "shuffle + LZ4 (filter 32004)": ["SHUF", "UD=32004,0,1,0"],
    "shuffle + bzip2 9 (filter 307)": ["SHUF", "UD=307,0,1,9"],
    "Blosc: bit shuffle + LZ4": ["UD=32001,0,7,0,0,0,0,5,2,1"],
    "Blosc: bit shuffle + Zstd 5": ["UD=32001,0,7,0,0,0,0,5,2,5"],
    "Blosc: byte shuffle + Zstd 5": ["UD=32001,0,7,0,0,0,0,5,1,5"],
}


def storage(path):
    with h5py.File(path, "r") as f:
        g = f["log/walls"]
        return {k: g[k].id.get_storage_size() for k in g}, len(g["t"])


def read_all(path, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        with h5py.File(path, "r") as f:
            g = f["log/walls"]
            data = {k: g[k][()] for k in g}
        best = min(best, time.perf_counter() - t0)
    return data, best


def analyze_cpu(analyze, path, repeat):
    best = float("inf")
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        r = subprocess.run([analyze, "stress", path, "--wall", "bottom", "--summary", "json"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            return None, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
        best = min(best, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return best, ""


def fail(message):
    """One line naming what was wrong, exit status 2 (as the programs)."""
    print(f"wall_log_codecs.py: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--analyze", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin",
                                                       "shearcell-analyze"))
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    src = os.path.join(a.run, "run.h5") if os.path.isdir(a.run) else a.run
    if not os.path.isfile(src):
        fail(f"{src}: no such run file")
    if shutil.which("h5repack") is None:
        fail("needs h5repack (Debian package hdf5-tools)")
    try:
        reference, _ = read_all(src, 1)
    except (OSError, KeyError) as e:
        fail(f"{src}: not a run file with a wall log ({e})")
    if "t" not in reference or len(reference["t"]) == 0:
        fail(f"{src}: the wall log is empty (the run logged no wall: output.log_walls)")
    work = tempfile.mkdtemp(prefix="wall-log-codecs.")
    try:
        rows = []
        for name, spec in CODECS.items():
            path = src
            if spec is not None:
                path = os.path.join(work, f"{len(rows)}.h5")
                args = ["h5repack"]
                for col in reference:
                    where = f"/log/walls/{col}"
                    for f in spec + ["FLET"]:
                        args += ["-f", f"{where}:{f}"]
                r = subprocess.run(args + [src, path], capture_output=True, text=True)
                if r.returncode != 0:
                    rows.append((name, None, f"h5repack failed: {(r.stderr.strip().splitlines() or ['?'])[-1]}"))
                    continue
            sizes, n = storage(path)
            data, t_read = read_all(path, a.repeat)
            same = all(np.array_equal(data[k].view(np.uint8), reference[k].view(np.uint8)) for k in reference)
            cpu, why = analyze_cpu(a.analyze, path, a.repeat)
            rows.append((name, dict(sizes=sizes, n=n, t_read=t_read, same=same, cpu=cpu), why))
        n = next(r[1]["n"] for r in rows if r[1])
        cols = list(reference)
        print(f"wall log of {src}: {n} records; bytes per record on disk, h5py read rate, stress (C++) rate")
        print("| codec | " + " | ".join(cols) + " | all B/record | h5py records/s | stress records/s | bit for bit |")
        print("|---|" + "---|" * (len(cols) + 4))
        for name, m, why in rows:
            if m is None:
                print(f"| {name} | " + " | ".join("" for _ in cols) + f" | {why} | | | |")
                continue
            per = [m["sizes"][c] / m["n"] for c in cols]
            rate = f"{m['n'] / m['cpu']:.3g}" if m["cpu"] else f"({why})"
            print(f"| {name} | " + " | ".join(f"{x:.2f}" for x in per) +
                  f" | {sum(per):.1f} | {m['n'] / m['t_read']:.3g} | {rate} | {'yes' if m['same'] else 'NO'} |")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
