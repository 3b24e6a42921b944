#!/usr/bin/python3
"""What the recipes' simulations cost, before they run (docs/cost.md).

  cost.py --scale S [--jobs] [--json]      collisions, CPU-hours and disk (run.h5 bytes) of every
                                           simulation of scale S, per recipe and in total
  cost.py --refresh RESULTS_DIR...         rebuild the rates table from the runs found there
  cost.py --scale S --compare RESULTS_DIR  the prediction against the finished runs of scale S
  cost.py --scale S --probe F              the --config until= list that runs every simulation of
                                           scale S to the fraction F of its duration (probe runs)
  options: --rates FILE (default recipes/rates.tsv), --bindir DIR (the shearcell whose `config`
           resolves the scenes; default as the registry's), --max-runtime MIN (a Slurm job's
           longest time; default the scale's `runtime` in scales.yaml)

The table (recipes/rates.tsv) holds one row per scene: a measured run's collisions at a few
times (1/512, 1/256, ..., 1/2, 3/4 of it and its end), the CPU per collision, the bytes per
collision and per simulated second, the peak memory. A scene's trajectory does not depend on
its duration or its output settings, so a run of the same scene at another scale is the same
run, shorter or longer: a prediction within the measured time is interpolated, beyond it
extrapolated with the rate of the last quarter, and a scene without a row takes the nearest
measured scene (the same INI first) with its collision curve read at equal strain (t V / V_row).
The Snakefile imports this module: its simulation jobs' Slurm time and memory, and the split of
a long job into resumed segments, come from `plan`. Standard library (+ PyYAML through the
registry); h5py and numpy only for --refresh.
"""
from __future__ import annotations

import argparse
import bisect
import glob
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import registry  # noqa: E402

RATES_FILE = os.path.join(HERE, "rates.tsv")
# a run's collisions are kept at these fractions of its measured time (and at its end)
FRACTIONS = tuple(2.0 ** -k for k in range(9, 0, -1)) + (0.75,)
STEADY = 0.15             # steady: the last quarter's rate within 15 % of the third's
RUNTIME_FACTOR = 1.5      # a job's Slurm time: 1.5 x its predicted CPU time ...
RUNTIME_MARGIN = 10.0     # ... + 10 min (start, checkpoints, a slower node)
DEFAULT_MEM_MB = 2000     # a job's memory when no run of its size reported its peak
COLUMNS = ("scene", "ini", "sets", "start", "request", "N", "V", "t", "collisions", "curve",
           "cpu_us", "bytes_coll", "bytes_s", "bytes_run", "peak_mb", "source")


class CostError(Exception):
    """A bad input: printed as one line, exit status 2."""


def sig(x, n=4) -> str:
    """x with n significant digits, as short as it reads."""
    if x is None:
        return "-"
    if x == 0:
        return "0"
    return f"{x:.{n}g}"


# --------------------------------------------------------------------------------------------
# The table

@dataclass
class Row:
    scene: str
    ini: str
    sets: tuple          # ((key, value), ...) as the scene's overrides
    start: str           # scene whose final state it starts from, "" if none
    request: str         # the scene's request hash when measured (registry.Scene.request_hash)
    N: int
    V: float             # rad/s
    t: float             # simulated seconds measured, from t = 0
    collisions: float    # in [0, t]
    curve: list          # collisions in [0, f t] for f in FRACTIONS
    cpu_us: float        # CPU microseconds per collision (the per-particle-second part removed)
    bytes_coll: float    # run.h5 bytes per collision (the wall log)
    bytes_s: float       # run.h5 bytes per simulated second (the series, profiles, ...)
    bytes_run: float     # run.h5 bytes whatever the duration (the snapshots: a count per run)
    peak_mb: float | None
    source: str          # where it was measured (the results directory's scale)

    def points(self):
        return ([0.0] + [f * self.t for f in FRACTIONS] + [self.t],
                [0.0] + list(self.curve) + [self.collisions])

    @property
    def rate(self) -> float:
        """Collisions per simulated second at the end: the last quarter's."""
        return (self.collisions - self.curve[-1]) / (0.25 * self.t)

    @property
    def trend(self) -> float:
        """Relative change of the rate from the third quarter of the measured time to the last."""
        a = (self.curve[-1] - self.curve[-2]) / (0.25 * self.t)
        b = self.rate
        return (b - a) / a if a > 0 else (0.0 if b == 0 else math.inf)

    @property
    def steady(self) -> bool:
        return abs(self.trend) <= STEADY

    def size(self) -> float:
        """run.h5 bytes at the end of the measurement."""
        return self.bytes_coll * self.collisions + self.bytes_s * self.t + self.bytes_run

    def collisions_at(self, T: float) -> float:
        if T <= self.t:
            ts, cs = self.points()
            k = min(max(bisect.bisect_right(ts, T) - 1, 0), len(ts) - 2)
            return cs[k] + (cs[k + 1] - cs[k]) * (T - ts[k]) / (ts[k + 1] - ts[k])
        return self.collisions + self.rate * (T - self.t)

    def time_at(self, C: float) -> float:
        """Inverse of collisions_at (collisions are non-decreasing in t)."""
        lo, hi = 0.0, max(self.t, 1e-9)
        while self.collisions_at(hi) < C and hi < 1e12:
            hi *= 2
        for _ in range(100):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if self.collisions_at(mid) < C else (lo, mid)
        return hi


class Rates:
    """recipes/rates.tsv: '#' lines are comments, but `# cpu_per_particle_second X` (the CPU a
    simulated second costs per particle besides collisions: sampling the series and profiles) and
    `# peak_mb_per_gb X` (how a run's peak memory grows with its run file); then a header line
    and one row per scene."""

    def __init__(self, path: str | None = None, rows=(), beta: float = 0.0, mem_slope: float = 0.0,
                 c0: float = 0.0):
        self.path = path
        self.rows: dict[str, Row] = {r.scene: r for r in rows}
        self.c0 = c0                  # CPU s of a run's start (the packing, the files)
        self.beta = beta              # CPU s per particle per simulated second
        self.mem_slope = mem_slope    # peak memory MB per GB of run.h5

    @classmethod
    def load(cls, path: str) -> "Rates":
        try:
            with open(path) as f:
                lines = f.read().splitlines()
        except OSError as e:
            raise CostError(f"{path}: cannot read the rates table ({e.strerror})") from None
        t = cls(path)
        header = None
        for i, line in enumerate(lines, 1):
            if not line.strip():
                continue
            if line.startswith("#"):
                m = re.match(r"#\s*(cpu_per_run|cpu_per_particle_second|peak_mb_per_gb)\s+(\S+)", line)
                if m:
                    x = _number(m.group(2), path, i, m.group(1))
                    if x < 0:
                        raise CostError(f"{path} line {i}: {m.group(1)} = {m.group(2)} is negative")
                    setattr(t, {"cpu_per_run": "c0", "cpu_per_particle_second": "beta",
                                "peak_mb_per_gb": "mem_slope"}[m.group(1)], x)
                continue
            cells = line.split("\t")
            if header is None:
                if tuple(cells) != COLUMNS:
                    raise CostError(f"{path} line {i}: the header must be the columns "
                                    f"{' '.join(COLUMNS)} separated by tabs")
                header = cells
                continue
            if len(cells) != len(COLUMNS):
                raise CostError(f"{path} line {i}: {len(cells)} cells, expected {len(COLUMNS)}")
            c = dict(zip(COLUMNS, cells))
            curve = [_number(x, path, i, "curve") for x in c["curve"].split(",")]
            if len(curve) != len(FRACTIONS) or min(curve) < 0 or curve != sorted(curve):
                raise CostError(f"{path} line {i}: curve must be {len(FRACTIONS)} non-decreasing "
                                "non-negative numbers")
            sets = tuple(tuple(kv.split("=", 1)) for kv in c["sets"].split(";")) if c["sets"] != "-" else ()
            if any(len(kv) != 2 for kv in sets):
                raise CostError(f"{path} line {i}: sets must be key=value;key=value or -")
            num = {k: _number(c[k], path, i, k) for k in ("N", "V", "t", "collisions", "cpu_us",
                                                          "bytes_coll", "bytes_s", "bytes_run")}
            if num["t"] <= 0 or min(num.values()) < 0:
                raise CostError(f"{path} line {i}: t must be positive and every number non-negative")
            row = Row(c["scene"], c["ini"], sets, "" if c["start"] == "-" else c["start"],
                      c["request"], int(num["N"]), num["V"], num["t"], num["collisions"], curve,
                      num["cpu_us"], num["bytes_coll"], num["bytes_s"], num["bytes_run"],
                      None if c["peak_mb"] == "-" else _number(c["peak_mb"], path, i, "peak_mb"),
                      c["source"])
            if row.scene in t.rows:
                raise CostError(f"{path} line {i}: scene {row.scene} has two rows")
            t.rows[row.scene] = row
        if header is None:
            raise CostError(f"{path}: no header line")
        return t

    def save(self, path: str, note: str = ""):
        out = ["# Measured costs of the recipes' scenes (recipes/cost.py --refresh; docs/cost.md).",
               "# curve: collisions in [0, f t] for f = 1/512, 1/256, ..., 1/2, 3/4; cpu_us: CPU "
               "microseconds per collision;",
               "# bytes_coll, bytes_s, bytes_run: run.h5 bytes per collision, per simulated second and per "
               "run (snapshots);",
               "# peak_mb: peak resident memory (MB); source: the scale it was measured at.",
               "# CPU besides collisions: a run's start (s) and per particle per simulated second (sampling",
               "# series and profiles); the peak memory's growth with the run file (MB per GB); fitted over the rows:",
               f"# cpu_per_run {sig(self.c0)}",
               f"# cpu_per_particle_second {sig(self.beta)}",
               f"# peak_mb_per_gb {sig(self.mem_slope)}"]
        if note:
            out.append(f"# {note}")
        out.append("\t".join(COLUMNS))
        for sid in sorted(self.rows):
            r = self.rows[sid]
            out.append("\t".join([
                r.scene, r.ini, ";".join(f"{k}={v}" for k, v in r.sets) or "-", r.start or "-",
                r.request, str(r.N), sig(r.V), sig(r.t, 6), str(round(r.collisions)),
                ",".join(str(round(x)) for x in r.curve), sig(r.cpu_us), sig(r.bytes_coll), sig(r.bytes_s), sig(r.bytes_run),
                sig(r.peak_mb, 3), r.source]))
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(out) + "\n")
        os.replace(tmp, path)


def _number(text, path, line, what) -> float:
    try:
        x = float(text)
    except ValueError:
        raise CostError(f"{path} line {line}: {what} = {text!r} is not a number") from None
    if not math.isfinite(x):
        raise CostError(f"{path} line {line}: {what} = {text} is not finite")
    return x


# --------------------------------------------------------------------------------------------
# Predictions

@dataclass
class Segment:
    until: float         # s: the segment runs the simulation to this time
    cpu_s: float         # its predicted CPU seconds
    runtime: int         # its Slurm time limit, minutes


@dataclass
class Job:
    """One simulation of a scale: what it is predicted to cost and how it is run."""
    scene: str
    duration: float
    collisions: float
    cpu_s: float
    bytes: float
    mem_mb: int
    basis: str           # "measured", "extrapolated" or "estimated"
    row: str             # the table row it comes from
    factor: float        # duration / the row's measured time (at equal strain for an estimate)
    steady: bool         # the row's rate was steady at the end of its measurement
    stale: bool = False  # the row was measured for another configuration of its scene
    segments: list = field(default_factory=list)
    log_walls: str = "all"    # the run's output.log_walls (registry.walls_read)
    bytes_all_walls: float = 0.0  # the disk had it logged every wall (the rows' own runs did)

    runtime: int = 0     # Slurm time limit of the whole job in one (at most max_runtime), minutes

    def segment(self, k: int) -> Segment:
        """Segment k (1-based); past the last (a plan made from another table): the last."""
        return self.segments[min(max(k, 1), len(self.segments)) - 1]

    @property
    def note(self) -> str:
        if self.basis == "estimated":
            s = f"~{self.row}" + (" (stale)" if self.stale else "")
        elif self.basis == "extrapolated":
            s = f"x{self.factor:.3g}"
        else:
            s = "="
        if self.factor > 1 and not self.steady:
            s += " unsteady"
        return s


def _distance(a: dict, b: dict) -> tuple:
    """How far two resolved configurations are apart: the number of physics keys that differ,
    then the sum of |log| of their ratios (1e-2 added, so 0 and 0.1 differ)."""
    keys = [k for k in a if not k.startswith(("output.", "run.", "init.")) and a[k] != b.get(k)]
    d = 0.0
    for k in keys:
        try:
            x, y = abs(float(a[k])), abs(float(b.get(k, "nan")))
            d += abs(math.log((x + 1e-2) / (y + 1e-2))) if math.isfinite(y) else 10
        except ValueError:
            d += 10
    return (len(keys), d)


class Predictor:
    def __init__(self, reg: registry.Registry, rates: Rates, max_runtime: float | None = None,
                 factor: float = RUNTIME_FACTOR, margin: float = RUNTIME_MARGIN):
        self.R = reg
        self.rates = rates
        self.max_runtime = float(max_runtime if max_runtime is not None else reg.conf["runtime"])
        self.factor, self.margin = factor, margin
        if self.max_runtime <= margin:
            raise CostError(f"max runtime {sig(self.max_runtime)} min: must exceed the margin "
                            f"{sig(margin)} min")
        self._config = {}
        self.stale = sorted(r.scene for r in rates.rows.values() if self._stale(r))
        self.valid = [r for r in rates.rows.values() if r.scene not in self.stale]

    def _stale(self, row: Row) -> bool:
        s = self.R.scenes.get(row.scene)
        return s is not None and s.request_hash() != row.request

    def _resolved(self, ini, sets) -> dict:
        key = (ini, tuple(sets))
        if key not in self._config:
            self._config[key] = self.R.configs.resolve(os.path.join(HERE, ini), sets)["config"]
        return self._config[key]

    def nearest(self, scene: registry.Scene) -> Row | None:
        """The measured scene nearest to `scene`: same INI and start first, then the fewest
        differing keys, then the smallest ratios; a row measured for another configuration of
        its scene loses a tie (so an edited INI leaves its scenes their own old rows)."""
        rows = list(self.rates.rows.values())
        if not rows:
            return None
        mine = self._resolved(scene.ini, scene.sets)

        def key(r):
            return (r.ini != scene.ini, r.start != scene.start,
                    *_distance(mine, self._resolved(r.ini, r.sets)), r.scene in self.stale, r.scene)
        return min(rows, key=key)

    def job(self, scene: registry.Scene) -> Job:
        T = scene.duration
        row = self.rates.rows.get(scene.id)
        if row is not None and scene.id not in self.stale:
            basis = "measured" if T <= row.t * (1 + 1e-5) else "extrapolated"  # t: 6 digits
            Tr = T
        else:
            row = self.nearest(scene)
            if row is None:
                raise CostError(f"{self.rates.path}: no measured scene to predict {scene.id} from "
                                "(the table is empty: refresh it from finished runs)")
            basis = "estimated"
            V = scene.V
            Tr = T * V / row.V if V > 0 and row.V > 0 else T  # equal strain
        C = row.collisions_at(Tr)
        N = int(scene.value("particles.n"))
        cpu = self.rates.c0 + C * row.cpu_us * 1e-6 + self.rates.beta * N * T
        # The rows' runs logged every wall, so bytes_coll is the wall log's: a run that logs none
        # has none of it; one that logs some walls is counted with all of them (an upper bound:
        # the table does not split the log by wall).
        walls = self.R.walls_read(scene)
        every = C * row.bytes_coll + row.bytes_s * T + row.bytes_run
        size = every - (C * row.bytes_coll if walls == "none" else 0.0)
        mem = self.memory(row, N, size)
        j = Job(scene.id, T, C, cpu, size, mem, basis, row.scene, Tr / row.t, row.steady,
                row.scene in self.stale, log_walls=walls, bytes_all_walls=every)
        j.segments = self.segments(scene, row, Tr / T if T > 0 else 1.0, N, j)
        j.runtime = self.runtime(cpu)
        return j

    def memory(self, row: Row, N: int, size: float) -> int:
        """mem_mb of a job writing `size` bytes: twice its peak + 100 MB, to the next 100 MB. The
        peak is the row's, grown with the run file past the row's own; without one, the largest
        of the rows of as many particles, each taken back to an empty file and grown to `size`."""
        slope = self.rates.mem_slope / 1e9
        if row.peak_mb is not None:
            peak = row.peak_mb + slope * max(0.0, size - row.size())
        else:
            empty = [r.peak_mb - slope * r.size() for r in self.valid if r.N == N and r.peak_mb is not None]
            if not empty:
                return DEFAULT_MEM_MB
            peak = max(empty) + slope * size
        return max(200, int(math.ceil((2 * peak + 100) / 100)) * 100)

    def runtime(self, cpu_s: float) -> int:
        return int(math.ceil(min(self.factor * cpu_s / 60 + self.margin, self.max_runtime)))

    def segments(self, scene, row, stretch, N, job) -> list:
        """The job as resumed segments of at most max_runtime each, split at equal predicted CPU
        time (`stretch`: the row's time per time of the job, V / V_row for an estimate);
        [Segment(duration, ...)] when one job fits."""
        per_job = (self.max_runtime - self.margin) * 60 / self.factor   # CPU s one job may use
        n = max(1, int(math.ceil(job.cpu_s / per_job))) if job.cpu_s > 0 else 1
        if n == 1:
            return [Segment(job.duration, job.cpu_s, self.runtime(job.cpu_s))]

        def cpu_at(t):
            return (self.rates.c0 if t > 0 else 0.0) + row.collisions_at(t * stretch) * row.cpu_us * 1e-6 \
                + self.rates.beta * N * t
        cuts = []
        for k in range(1, n):
            target, lo, hi = job.cpu_s * k / n, 0.0, job.duration
            for _ in range(80):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if cpu_at(mid) < target else (lo, mid)
            cuts.append(float(sig(hi, 6)))
        cuts.append(job.duration)
        out, prev = [], 0.0
        for u in cuts:
            c = cpu_at(u) - cpu_at(prev)
            out.append(Segment(u, c, self.runtime(c)))
            prev = u
        return out


def recipe_scenes(R: registry.Registry, label: str) -> list[str]:
    """Every simulation a figure needs: its entries', analyses' and fits' scenes and the runs
    they start from."""
    fig = R.figures[label]
    ids = {e.scene for entries in fig.groups.values() for e in entries}
    ids |= {s for (s, _) in fig.analyses}
    for f in fig.fits.values():
        ids |= set(f.scenes)
    todo = list(ids)
    while todo:
        s = R.scenes[todo.pop()].start
        if s and s not in ids:
            ids.add(s)
            todo.append(s)
    return sorted(ids)


def plan(R: registry.Registry, rates: Rates, **kw) -> dict[str, Job]:
    P = Predictor(R, rates, **kw)
    return {sid: P.job(s) for sid, s in R.scenes.items()}


def report(R: registry.Registry, rates: Rates, jobs=False, as_json=False, **kw) -> str:
    P = Predictor(R, rates, **kw)
    J = {sid: P.job(s) for sid, s in R.scenes.items()}
    recipes = {}
    for label in registry.LABELS:
        ids = recipe_scenes(R, label)
        recipes[label] = {"jobs": ids, **_sums([J[s] for s in ids])}
    total = {"jobs": sorted(J), **_sums(J.values())}
    if as_json:
        return json.dumps({
            "scale": R.scale, "rates": rates.path, "stale_rows": P.stale,
            "max_runtime_min": P.max_runtime, "recipes": recipes, "total": total,
            "jobs": {sid: {"duration": j.duration, "collisions": j.collisions, "cpu_h": j.cpu_s / 3600,
                           "bytes": j.bytes, "bytes_all_walls": j.bytes_all_walls, "log_walls": j.log_walls,
                           "mem_mb": j.mem_mb, "basis": j.basis, "row": j.row,
                           "factor": j.factor, "steady": j.steady, "note": j.note,
                           "segments": [{"until": g.until, "cpu_h": g.cpu_s / 3600, "runtime_min": g.runtime}
                                        for g in j.segments]}
                     for sid, j in J.items()}}, indent=1)
    lines = [f"cost of the {R.scale} scale: {len(J)} simulations, from {os.path.relpath(rates.path)} "
             f"({len(rates.rows)} measured scenes); a Slurm job at most {sig(P.max_runtime)} min"]
    if P.stale:
        lines.append(f"  stale: {len(P.stale)} rows measured for another configuration of their "
                     f"scene ({', '.join(P.stale)}), used only when nothing else is: refresh them")
    fmt_row = "{:<11} {:>4} {:>11} {:>9} {:>9}  {}"
    lines.append(fmt_row.format("recipe", "sims", "collisions", "CPU-h", "disk GB", "basis"))
    for label, r in recipes.items():
        lines.append(fmt_row.format(label, len(r["jobs"]), sig(r["collisions"], 3), sig(r["cpu_h"], 3),
                                    sig(r["bytes"] / 1e9, 3), _basis([J[s] for s in r["jobs"]])))
    lines.append(fmt_row.format("all", len(J), sig(total["collisions"], 3), sig(total["cpu_h"], 3),
                                sig(total["bytes"] / 1e9, 3), _basis(J.values())))
    some = [j for j in J.values() if j.log_walls not in ("none", "all")]
    lines.append(f"  disk: {sum(j.log_walls == 'none' for j in J.values())} simulations log no wall (no wall log "
                 f"counted), {len(some)} some walls (counted with every wall: an upper bound); every wall "
                 f"logged: {sig(sum(j.bytes_all_walls for j in J.values()) / 1e9, 3)} GB")
    lines.append("  each simulation once in `all` (recipes share runs); basis: = within a measured run, "
                 "xF extrapolated F times its measured time, ~ estimated from the nearest measured "
                 "scene at equal strain, unsteady: its rate still changed by > "
                 f"{STEADY:.0%} from the third quarter of its measured time to the last")
    if jobs:
        f2 = "{:<44} {:>8} {:>10} {:>8} {:>8} {:>6}  {:<16} {}"
        lines.append(f2.format("simulation", "T (s)", "collisions", "CPU-h", "disk GB", "mem MB",
                               "Slurm jobs", "basis"))
        for sid, j in sorted(J.items()):
            segs = j.segments
            slurm = (f"1 x {segs[0].runtime} min" if len(segs) == 1
                     else f"{len(segs)} x <= {max(g.runtime for g in segs)} min")
            lines.append(f2.format(sid, sig(j.duration), sig(j.collisions, 3), sig(j.cpu_s / 3600, 3),
                                   sig(j.bytes / 1e9, 3), j.mem_mb, slurm, j.note))
    return "\n".join(lines)


def _sums(jobs) -> dict:
    jobs = list(jobs)
    return {"collisions": sum(j.collisions for j in jobs), "cpu_h": sum(j.cpu_s for j in jobs) / 3600,
            "bytes": sum(j.bytes for j in jobs)}


def _basis(jobs) -> str:
    jobs = list(jobs)
    parts = []
    n = sum(j.basis == "measured" for j in jobs)
    if n:
        parts.append(f"{n} =")
    x = [j.factor for j in jobs if j.basis == "extrapolated"]
    if x:
        parts.append(f"{len(x)} x{min(x):.2g}-{max(x):.3g}" if len(x) > 1 else f"1 x{x[0]:.3g}")
    e = sum(j.basis == "estimated" for j in jobs)
    if e:
        parts.append(f"{e} ~")
    u = sum(j.factor > 1 and not j.steady for j in jobs)
    if u:
        parts.append(f"{u} unsteady")
    return ", ".join(parts)


# --------------------------------------------------------------------------------------------
# Runs on disk: run.log's start and end lines, run.h5

_NUM = r"([-+0-9.eE]+)"
START = re.compile(r"shearcell: start \((run|resume)\) .*?N = (\d+),.*; t = " + _NUM + r" -> " + _NUM + r" s\s*$")
END = re.compile(r"shearcell: end at t = " + _NUM + r" s: (\d+) events, (\d+) collisions, wall " + _NUM +
                 r" s, CPU " + _NUM + r" s, .*? MB written \(run\.h5 " + _NUM + r" MB\)"
                 r"(?:, peak memory " + _NUM + r" MB)?")


@dataclass
class RunLog:
    dir: str
    target: float        # the last start line's end time (s)
    t: float             # the last end line's time (s)
    collisions: int      # summed over every process's end line
    cpu: float           # s, summed
    peak_mb: float | None
    ends: int

    @property
    def finished(self) -> bool:
        return self.ends > 0 and self.t >= self.target * (1 - 1e-3)


def read_run_log(d: str) -> RunLog | None:
    """The run.log of run directory d: None without any end line (never finished a process)."""
    try:
        with open(os.path.join(d, "run.log"), errors="replace") as f:
            text = f.read().splitlines()
    except OSError:
        return None
    target, t, coll, cpu, peak, ends = 0.0, 0.0, 0, 0.0, None, 0
    for line in text:
        m = START.search(line)
        if m:
            target = float(m.group(4))
            continue
        m = END.search(line)
        if m:
            ends += 1
            t = float(m.group(1))
            coll += int(m.group(3))
            cpu += float(m.group(5))
            if m.group(7):
                peak = max(peak or 0.0, float(m.group(7)))
    if not ends:
        return None
    return RunLog(d, target, t, coll, cpu, peak, ends)


def run_h5_facts(path: str):
    """(series times, cumulative collisions, wall-log bytes, snapshot bytes) of a run file, or None when it
    cannot be read (no h5py, not a run file)."""
    try:
        sys.path.insert(0, os.path.join(registry.ROOT, "python"))
        import h5py
        from shearcell import open_run_file  # noqa: E402
        with open_run_file(path) as f:
            t = f["series/t"][()]
            c = f["series/collisions_pp"][()] + f["series/collisions_wall"][()]
            n = min(len(t), len(c))

            def stored(group):
                if group not in f:
                    return 0.0
                g = f[group]
                return float(sum(g[k].id.get_storage_size() for k in g if isinstance(g[k], h5py.Dataset)))
            return t[:n].tolist(), c[:n].tolist(), stored("log/walls"), stored("snapshots")
    except Exception:  # noqa: BLE001 -- any unreadable file falls back to run.log alone
        return None


def measure(d: str, scene: registry.Scene, source: str) -> tuple[Row | None, str]:
    """A table row from run directory d of `scene` (beta applied later), or (None, why not)."""
    log = read_run_log(d)
    if log is None:
        return None, "no end line in run.log"
    if log.t <= 0 or log.collisions <= 0:
        return None, "no collisions"
    try:
        size = float(os.path.getsize(os.path.join(d, "run.h5")))
    except OSError:
        return None, "no run.h5"
    try:
        with open(os.path.join(d, "request")) as f:
            request = f.read().strip()
    except OSError:
        request = "-"
    T, C = log.t, float(log.collisions)
    facts = run_h5_facts(os.path.join(d, "run.h5"))
    if facts and len(facts[0]) > 1:
        ts, cs, wall_bytes, snap_bytes = facts
        edges = [T * f for f in FRACTIONS] + [T]

        def at(x):
            i = min(max(bisect.bisect_right(ts, x) - 1, 0), len(ts) - 2)
            t0, t1 = ts[i], ts[i + 1]
            return cs[i] + (cs[i + 1] - cs[i]) * ((x - t0) / (t1 - t0) if t1 > t0 else 0.0)
        cum = [at(x) for x in edges]
        scale = C / cum[-1] if cum[-1] > 0 else 1.0    # the end lines' exact count
        curve = [min(C, max(0.0, x * scale)) for x in cum[:-1]]
        curve = [max(curve[:k + 1]) for k in range(len(curve))]  # non-decreasing
        bytes_coll, bytes_s, bytes_run = wall_bytes / C, max(0.0, size - wall_bytes - snap_bytes) / T, snap_bytes
    else:
        curve = [C * f for f in FRACTIONS]
        bytes_coll, bytes_s, bytes_run = size / C, 0.0, 0.0
    cfg = scene.resolved()["config"]
    row = Row(scene.id, scene.ini, scene.sets, scene.start, request, int(cfg["particles.n"]), scene.V,
              T, C, curve, log.cpu / C * 1e6, bytes_coll, bytes_s, bytes_run, log.peak_mb, source)
    row._cpu = log.cpu  # noqa: SLF001 -- kept for fitting beta
    return row, ""


def fit_cpu(rows):
    """(CPU of a run's start, CPU per particle per simulated second besides collisions), by
    least squares over the runs: CPU = c0 + a_ini C + beta N t, one a per INI (the scene's
    kind); None without enough runs."""
    rows = [r for runs in rows for r in runs if hasattr(r, "_cpu")]
    inis = sorted({r.ini for r in rows})
    if len(rows) < len(inis) + 4:
        return None
    try:
        import numpy as np
    except ImportError:
        return None
    A = np.zeros((len(rows), len(inis) + 2))
    b = np.zeros(len(rows))
    for i, r in enumerate(rows):
        w = 1.0 / max(r._cpu, 1e-3)          # relative errors: each run counts alike
        A[i, inis.index(r.ini)] = r.collisions * w
        A[i, -2] = w
        A[i, -1] = r.N * r.t * w
        b[i] = r._cpu * w
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return max(0.0, float(x[-2])), max(0.0, float(x[-1]))


def fit_mem_slope(rows) -> float | None:
    """Peak memory MB per GB of run file, a straight line through the rows that report it."""
    pts = [(r.size() / 1e9, r.peak_mb) for runs in rows for r in runs if r.peak_mb is not None]
    if len(pts) < 3 or max(x for x, _ in pts) - min(x for x, _ in pts) < 0.1:
        return None
    n = len(pts)
    mx, my = sum(x for x, _ in pts) / n, sum(y for _, y in pts) / n
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return max(0.0, sum((x - mx) * (y - my) for x, y in pts) / sxx)


def run_dirs(paths) -> list[tuple[str, str]]:
    """(run directory, its scale name or '') under each path: a results directory
    (results/<scale>/runs/*), one scale's (runs/*), a runs directory or one run."""
    out = []
    for p in paths:
        if not os.path.isdir(p):
            raise CostError(f"--refresh {p}: no such directory")
        p = os.path.abspath(p)
        if os.path.exists(os.path.join(p, "run.log")):
            found = [p]
        else:
            found = (glob.glob(os.path.join(p, "*", "runs", "*", "run.log"))
                     + glob.glob(os.path.join(p, "runs", "*", "run.log"))
                     + glob.glob(os.path.join(p, "*", "run.log")))
            found = sorted({os.path.dirname(f) for f in found})
        for d in found:
            parts = d.split(os.sep)
            scale = parts[-3] if len(parts) >= 3 and parts[-2] == "runs" else ""
            out.append((d, scale))
    return out


def refresh(paths, rates: Rates, bindir=None, log=sys.stderr) -> Rates:
    """The table with a row for every finished run found under paths: a row is replaced by a run
    of the scene's present configuration measured over a longer time."""
    regs = [registry.Registry(s, bindir=bindir) for s in registry.SCALES]
    scenes = {}
    for R in regs:
        for sid, s in R.scenes.items():
            scenes.setdefault(sid, s)
    new = {}
    skipped = []
    for d, scale in run_dirs(paths):
        sid = os.path.basename(d)
        s = scenes.get(sid)
        if s is None:
            skipped.append(f"{sid} (no such scene)")
            continue
        row, why = measure(d, s, scale or "-")
        if row is None:
            skipped.append(f"{sid} ({why})")
            continue
        if row.request != s.request_hash():
            skipped.append(f"{sid} (measured for another configuration)")
            continue
        new.setdefault(sid, []).append(row)
    fit = fit_cpu(new.values())
    slope = fit_mem_slope(new.values())
    c0, beta = (rates.c0, rates.beta) if fit is None else fit
    out = Rates(rates.path, beta=beta, mem_slope=rates.mem_slope if slope is None else slope, c0=c0)
    for sid, r in rates.rows.items():
        s = scenes.get(sid)
        if s is not None and s.request_hash() == r.request:
            out.rows[sid] = r
    for sid, runs in new.items():
        for r in runs:
            r.cpu_us = max(0.0, (r._cpu - out.c0 - out.beta * r.N * r.t) / r.collisions * 1e6)
        r = max(runs, key=lambda x: x.t)
        old = out.rows.get(sid)
        if old is not None and old.t > r.t:
            runs.append(old)
            r = old
        if r.peak_mb is None:  # a run by a build that does not say: a shorter run's, grown
            known = [x for x in runs if x.peak_mb is not None]
            if known:
                x = max(known, key=lambda x: x.t)
                r.peak_mb = x.peak_mb + out.mem_slope * max(0.0, r.size() - x.size()) / 1e9
        out.rows[sid] = r
    print(f"cost: {sum(len(v) for v in new.values())} runs measured, {len(out.rows)} rows, "
          f"cpu_per_run {sig(out.c0)}, cpu_per_particle_second {sig(out.beta)}, "
          f"peak_mb_per_gb {sig(out.mem_slope)}" + (f"; skipped {len(skipped)}: {', '.join(skipped)}" if skipped else ""),
          file=log)
    return out


def compare(R: registry.Registry, rates: Rates, results: str, as_json=False, **kw) -> str:
    """The prediction of every recipe against its finished runs in `results`."""
    runs = os.path.join(results, "runs") if os.path.isdir(os.path.join(results, "runs")) \
        else os.path.join(results, R.scale, "runs")
    if not os.path.isdir(runs):
        raise CostError(f"--compare {results}: no runs directory (results/{R.scale}/runs)")
    P = Predictor(R, rates, **kw)
    measured = {}
    for sid, s in R.scenes.items():
        log = read_run_log(os.path.join(runs, sid))
        if log and log.finished and abs(log.t - s.duration) <= 1e-3 * s.duration:
            try:
                size = float(os.path.getsize(os.path.join(runs, sid, "run.h5")))
            except OSError:
                continue
            measured[sid] = {"collisions": float(log.collisions), "cpu_h": log.cpu / 3600, "bytes": size}
    pred = {sid: P.job(R.scenes[sid]) for sid in measured}
    out = {}
    for label in list(registry.LABELS) + ["all"]:
        ids = [s for s in (recipe_scenes(R, label) if label != "all" else sorted(R.scenes)) if s in measured]
        n = len(recipe_scenes(R, label)) if label != "all" else len(R.scenes)
        m = {k: sum(measured[s][k] for s in ids) for k in ("collisions", "cpu_h", "bytes")}
        p = _sums(pred[s] for s in ids)
        out[label] = {"finished": len(ids), "jobs": n, "measured": m, "predicted": p}
    if as_json:
        return json.dumps({"scale": R.scale, "rates": rates.path, "results": results, "recipes": out,
                           "jobs": {s: {"measured": measured[s], "predicted": _sums([pred[s]]),
                                        "note": pred[s].note} for s in measured}}, indent=1)
    f = "{:<10} {:>5}  {:>10} {:>10} {:>6}  {:>7} {:>7} {:>6}  {:>7} {:>7} {:>6}"
    lines = [f"the {R.scale} scale predicted from {os.path.relpath(rates.path)} against the runs in {results}",
             f.format("recipe", "runs", "coll pred", "measured", "ratio", "CPU-h p", "meas", "ratio",
                      "GB pred", "meas", "ratio")]
    for label, o in out.items():
        if not o["finished"]:
            lines.append(f"{label:<10} {0:>2}/{o['jobs']:<2}")
            continue
        p, m = o["predicted"], o["measured"]
        lines.append(f.format(label, f"{o['finished']}/{o['jobs']}",
                              sig(p["collisions"], 3), sig(m["collisions"], 3), _ratio(p["collisions"], m["collisions"]),
                              sig(p["cpu_h"], 3), sig(m["cpu_h"], 3), _ratio(p["cpu_h"], m["cpu_h"]),
                              sig(p["bytes"] / 1e9, 3), sig(m["bytes"] / 1e9, 3), _ratio(p["bytes"], m["bytes"])))
    return "\n".join(lines)


def _ratio(p, m) -> str:
    return f"{p / m:.2f}" if m > 0 else "-"


# --------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CostError(message)


def main(argv=None) -> int:
    ap = _Parser(prog="cost.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scale")
    ap.add_argument("--rates", default=RATES_FILE)
    ap.add_argument("--bindir", default=None)
    ap.add_argument("--max-runtime", type=float, default=None)
    ap.add_argument("--jobs", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--refresh", nargs="+", metavar="RESULTS_DIR")
    ap.add_argument("--compare", metavar="RESULTS_DIR")
    ap.add_argument("--probe", type=float, metavar="F")
    try:
        a = ap.parse_args(argv)
        if a.scale is not None and a.scale not in registry.SCALES:
            raise CostError(f"--scale {a.scale}: must be one of {', '.join(registry.SCALES)}")
        if a.refresh:
            old = Rates.load(a.rates) if os.path.exists(a.rates) else Rates(a.rates)
            refresh(a.refresh, old, bindir=a.bindir).save(a.rates)
            return 0
        if a.scale is None:
            raise CostError("give --scale smoke|quick|paper (or --refresh RESULTS_DIR)")
        R = registry.Registry(a.scale, bindir=a.bindir)
        if a.probe is not None:
            if not 0 < a.probe <= 1:
                raise CostError(f"--probe {a.probe}: must be a fraction in (0, 1]")
            print(",".join(f"{sid}:{sig(s.duration * a.probe)}" for sid, s in R.scenes.items()))
            return 0
        rates = Rates.load(a.rates)
        kw = {"max_runtime": a.max_runtime}
        if a.compare:
            print(compare(R, rates, a.compare, as_json=a.json, **kw))
        else:
            print(report(R, rates, jobs=a.jobs, as_json=a.json, **kw))
        return 0
    except (CostError, ValueError, FileNotFoundError) as e:
        print(f"cost: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
