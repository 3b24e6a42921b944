"""The recipes: for every figure label, which runs, which analyses and which plot.

One description shared by the Snakefile (which turns it into jobs) and the plot scripts (which
find their inputs through it), so a path or a sweep is written down once. Scale parameters come
from scales.yaml, configuration facts (defaults, includes, T_w) from `shearcell config --json`.
Standard library + PyYAML only (the Snakefile imports it too).

Vocabulary:
  Scene     one simulation: a scene INI (relative to recipes/), --set overrides and a duration.
            Its id names the run directory results/<scale>/runs/<id>/. Overrides equal to the
            INI's own value are dropped, so two recipes asking for the same physics share a run
            (cv's V = 10, nu = 0.4 point *is* gb (a)); the longest requested duration wins.
  Analysis  one shearcell-analyze call on one run -> results/<scale>/analysis/<scene>/<name>.h5.
            Arguments starting with '=' are expressions in T0, T (run start and end, s) and Tw
            (the run's wall period, s), evaluated by analyze.py from the run file.
  Fit       one `shearcell-analyze fit KIND` across runs -> results/<scale>/analysis/fits/<name>.h5.
  Figure    panels -> ordered groups of entries (key, scene, legend text) plus the analyses and
            fits its plot reads; target results/<scale>/figures/<label>.{png,pdf,h5}.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import subprocess
from dataclasses import dataclass, field

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCALES_FILE = os.path.join(HERE, "scales.yaml")
SCALES = ("smoke", "quick", "paper")

# Figure labels in the paper's order (plus table nosh and the pictures).
LABELS = ("gb", "wide_01", "bnosh1", "bnosh3", "bnosh4", "bnosh5", "mu0.45", "nosh", "bsh", "bsw",
          "forces_1", "forces_2", "rms1", "time_sig", "f_base_02", "f_03", "cp_bw", "bagnold01",
          "cv", "gb_conf", "fsensors")

# Short names of swept keys in scene ids.
ALIASES = {"top.omega": "V", "bottom.omega": "Vb", "cell.nu": "nu", "top.mu": "mutop",
           "bottom.mu": "mubot", "top.epsilon": "epstop", "bottom.epsilon": "epsbot",
           "top.beta0": "b0top", "bottom.beta0": "b0bot", "bottom.amplitude": "A",
           "bottom.angular_frequency": "w", "side.epsilon": "epss", "side.mu": "mus"}

# --------------------------------------------------------------------------------------------
# Configuration facts, from the engine: `shearcell config INI --set ... --json` resolves a scene
# exactly as `shearcell run` would (its reader, includes, defaults, derived intervals, T_w), so
# the recipes hold no parser, defaults or formula of their own (docs/recipes.md, "Configuration
# facts"). After a run, its own file says what it ran (python/shearcell: open_run).

def default_bindir() -> str:
    """Where the programs are unless told: $SHEARCELL_BINDIR, else <repo>/build/bin (the
    Snakefile's default, which it builds when missing)."""
    return os.environ.get("SHEARCELL_BINDIR") or os.path.join(ROOT, "build", "bin")


class Configs:
    """Resolved configurations of INI + overrides, memoised in this process and on disk.

    A cached answer is used only while the shearcell binary (path, size, mtime) and the content
    of every file it read (the INI and its includes, as the engine lists them) are unchanged, so
    editing an INI or rebuilding the engine re-resolves. Without a writable cache directory each
    process asks shearcell (~20 ms a call)."""

    def __init__(self, bindir: str, cache_dir: str | None = None):
        self.shearcell = os.path.join(os.path.abspath(bindir), "shearcell")
        self.cache_dir = cache_dir
        self._memo: dict[tuple, dict] = {}
        self._binary_id = None

    def binary_id(self) -> list:
        if self._binary_id is None:
            try:
                st = os.stat(self.shearcell)
            except OSError:
                raise FileNotFoundError(
                    f"{self.shearcell}: no shearcell program, which the recipes ask for the scenes' "
                    "configurations: build it (scripts/build.sh) or give its directory "
                    "(--config bindir=DIR, --bindir DIR or $SHEARCELL_BINDIR)") from None
            self._binary_id = [os.path.realpath(self.shearcell), st.st_size, st.st_mtime_ns]
        return self._binary_id

    def resolve(self, ini: str, sets=()) -> dict:
        """`shearcell config INI --set k=v ... --json` as a dict: "config" (key -> value text, as
        run.h5 stores it), "derived" (wall_period), "files" (the INI and its includes), "ini"."""
        ini = os.path.abspath(ini)
        sets = tuple((str(k), str(v)) for k, v in sets)
        key = (ini, sets)
        if key in self._memo:
            return self._memo[key]
        request = [self.binary_id(), ini, [list(kv) for kv in sets]]
        cache = None
        if self.cache_dir:
            name = hashlib.sha256(json.dumps(request).encode()).hexdigest()[:32] + ".json"
            cache = os.path.join(self.cache_dir, name)
        doc = self._cached(cache, request)
        if doc is None:
            cmd = [self.shearcell, "config", ini, *[f"--set={k}={v}" for k, v in sets], "--json"]
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            if p.returncode != 0:
                line = (p.stderr.strip().splitlines() or [f"exit status {p.returncode}"])[-1]
                overrides = "".join(f" --set {k}={v}" for k, v in sets)
                raise ValueError(f"recipes: {os.path.relpath(ini, HERE)}{overrides}: {line}")
            doc = json.loads(p.stdout)
            self._store(cache, request, doc)
        self._memo[key] = doc
        return doc

    @staticmethod
    def _digest(path: str) -> str:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()

    def _cached(self, cache, request):
        if cache is None or not os.path.exists(cache):
            return None
        try:
            with open(cache) as f:
                entry = json.load(f)
            if entry["request"] != request:
                return None
            if any(self._digest(p) != h for p, h in entry["digests"].items()):
                return None
            return entry["doc"]
        except (OSError, ValueError, KeyError, TypeError):
            return None  # unreadable or stale: ask again

    def _store(self, cache, request, doc):
        if cache is None:
            return
        try:
            os.makedirs(self.cache_dir, exist_ok=True)
            entry = {"request": request, "digests": {p: self._digest(p) for p in doc["files"]}, "doc": doc}
            tmp = f"{cache}.{os.getpid()}.tmp"
            with open(tmp, "w") as f:
                json.dump(entry, f)
            os.replace(tmp, cache)
        except OSError:
            pass  # a read-only results directory: no cache, the answer stands


def shear_rate(config) -> float:
    """V = |Omega_top - Omega_bottom| (rad/s) of a resolved configuration (a scene's, or a run
    file's: open_run(...).config)."""
    return abs(float(config["top.omega"]) - float(config["bottom.omega"]))


def fmt(x) -> str:
    """A number as it appears in ids and --set values: shortest round-trip form."""
    if isinstance(x, str):
        return x
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


# --------------------------------------------------------------------------------------------
# Scenes, analyses, fits, figures

@dataclass
class Scene:
    id: str
    ini: str                       # relative to recipes/
    sets: tuple                    # ((key, value-string), ...) sorted by key
    duration: float                # s
    start: str = ""                # scene id whose newest checkpoint is the initial state (init.from)
    snapshots: int = 0             # snapshots over the run (output.snapshot_dt = duration / this); 0: none
    configs: Configs | None = field(default=None, repr=False, compare=False)

    def resolved(self) -> dict:
        """`shearcell config --json` of the INI with the scene's overrides (Configs.resolve)."""
        return self.configs.resolve(os.path.join(HERE, self.ini), self.sets)

    def value(self, key: str) -> str:
        """The value of a config key as the run will store it (before the run; after it, the run
        file's own: open_run(...).config)."""
        return self.resolved()["config"][key]

    @property
    def V(self) -> float:
        return shear_rate(self.resolved()["config"])

    @property
    def wall_period(self) -> float:
        """T_w (s), as the engine derives it."""
        return float(self.resolved()["derived"]["wall_period"]["value"])

    @property
    def files(self) -> list[str]:
        """The INI and every file it includes, as the engine reads them (the simulation's inputs)."""
        return self.resolved()["files"]

    def request_hash(self) -> str:
        """Identifies the physics of the run (INI contents with includes, overrides) but not its
        duration: a longer duration extends an existing run by resuming it."""
        h = hashlib.sha256()
        for p in self.files:
            with open(p, "rb") as f:
                h.update(f.read())
        h.update(repr(self.sets).encode())
        if self.start:
            h.update(("start:" + self.start).encode())
        if self.snapshots:
            h.update(("snapshots:" + str(self.snapshots)).encode())
        return h.hexdigest()[:16]


@dataclass
class Analysis:
    scene: str
    name: str
    args: tuple
    threads: int = 1


@dataclass
class Fit:
    name: str
    kind: str
    scenes: tuple
    args: tuple


@dataclass
class Entry:
    key: str       # unique within the figure, e.g. "a" or "V=35"
    scene: str     # scene id
    legend: str


@dataclass
class Figure:
    label: str
    scale: str
    groups: dict = field(default_factory=dict)      # group -> [Entry]
    analyses: dict = field(default_factory=dict)    # (scene, name) -> Analysis
    fits: dict = field(default_factory=dict)        # name -> Fit
    params: dict = field(default_factory=dict)      # recipe parameters of this scale

    def entries(self, group: str) -> list[Entry]:
        return self.groups[group]


class Registry:
    """Every scene, analysis, fit and figure of one scale."""

    def __init__(self, scale: str, results: str = "results", bindir: str | None = None,
                 configs: Configs | None = None):
        """bindir: where the shearcell program is (default_bindir()); configs: a Configs to share
        (the Snakefile's registries share one)."""
        if scale not in SCALES:
            raise ValueError(f"scale = {scale}: must be one of {', '.join(SCALES)}")
        with open(SCALES_FILE) as f:
            self.conf = yaml.safe_load(f)[scale]
        self.scale = scale
        self.results = results
        self.configs = configs or Configs(bindir or default_bindir(), os.path.join(results, ".configs"))
        self.scenes: dict[str, Scene] = {}
        self.analyses: dict[tuple, Analysis] = {}
        self.fits: dict[str, Fit] = {}
        self.figures: dict[str, Figure] = {}
        for label in LABELS:
            fig = Figure(label, scale, params=dict(self.conf["recipes"].get(label, {})))
            BUILDERS[label](self, fig)
            self.figures[label] = fig

    # -- paths
    def run_dir(self, scene_id: str) -> str:
        return os.path.join(self.results, self.scale, "runs", scene_id)

    def run_file(self, scene_id: str) -> str:
        return os.path.join(self.run_dir(scene_id), "run.h5")

    def run_done(self, scene_id: str) -> str:
        return os.path.join(self.run_dir(scene_id), "info.json")

    def analysis_file(self, scene_id: str, name: str) -> str:
        return os.path.join(self.results, self.scale, "analysis", scene_id, name + ".h5")

    def fit_file(self, name: str) -> str:
        return os.path.join(self.results, self.scale, "analysis", "fits", name + ".h5")

    def figure_prefix(self, label: str) -> str:
        return os.path.join(self.results, self.scale, "figures", label)

    # -- building blocks used by the recipe builders
    def scene(self, ini: str, duration: float, start: "Scene | None" = None, **sets) -> Scene:
        """Register (or reuse) the scene INI + overrides; keys are given as top__omega=10. With
        `start`, the run starts from that scene's final state (init.from; a change of cell.nu
        compresses it, docs/init-from.md). An override that leaves the configuration as the INI
        alone gives it (the engine's resolution, Configs) is dropped: the scene is the INI's."""
        path = os.path.join(HERE, ini)
        base = self.configs.resolve(path)["config"]
        kept = []
        for k, v in sets.items():
            key = k.replace("__", ".")
            v = fmt(v)
            if self.configs.resolve(path, [(key, v)])["config"] != base:
                kept.append((key, v))
        kept.sort()
        sid = ini[:-4].replace("/", "-")
        for key, v in kept:
            sid += "_" + ALIASES.get(key, key.replace(".", "-")) + v
        if start is not None:
            sid += "_from-" + start.id
        s = self.scenes.get(sid)
        if s is None:
            s = self.scenes[sid] = Scene(sid, ini, tuple(kept), float(duration), start.id if start else "",
                                         configs=self.configs)
        else:
            s.duration = max(s.duration, float(duration))
        return s

    def strain_duration(self, p: dict, V: float) -> float:
        """Duration of a sweep point at shear rate V from strain, clamped to [min, max]."""
        d = p["strain"] / V
        return min(max(d, p.get("min_duration", 0.0)), p.get("max_duration", math.inf))

    def analysis(self, fig: Figure, scene: Scene, name: str, *args, threads: int = 1) -> Analysis:
        a = Analysis(scene.id, name, tuple(str(x) for x in args), threads)
        old = self.analyses.get((scene.id, name))
        if old is not None and old.args != a.args:
            raise ValueError(f"analysis {name} of {scene.id}: defined twice with different "
                             f"arguments {old.args} and {a.args}")
        self.analyses[(scene.id, name)] = a
        fig.analyses[(scene.id, name)] = a
        return a

    def fit(self, fig: Figure, name: str, kind: str, scenes, *args) -> Fit:
        f = Fit(name, kind, tuple(s.id for s in scenes), tuple(str(x) for x in args))
        self.fits[name] = f
        fig.fits[name] = f
        return f

    def steady(self) -> list[str]:
        """--from/--to of the steady window: the last steady_fraction of the run."""
        f = self.conf["steady_fraction"]
        return ["--from", f"=T-{f}*(T-T0)", "--to", "=T"]

    # Batch means: the steady window cut into BLOCKS consecutive blocks of equal time, each
    # analysed on its own (analysis `<name>-block<k>`, k = 1 .. BLOCKS), so that any number a
    # figure or validate.py derives from a result (a maximum over bins, a difference, a width)
    # has a standard error, std over the blocks / sqrt(BLOCKS) (docs/validation.md).
    BLOCKS = 5

    def steady_block(self, b: int) -> list[str]:
        """--from/--to of block b (0-based) of the steady window's BLOCKS blocks."""
        f, n = self.conf["steady_fraction"], self.BLOCKS
        lo = f"=T-{f}*(T-T0)*{(n - b) / n}"
        hi = "=T" if b == n - 1 else f"=T-{f}*(T-T0)*{(n - b - 1) / n}"
        return ["--from", lo, "--to", hi]

    def blocked(self, fig, s, name, *args, per_window=None):
        """Analysis `name` (args without a time range) over the steady window, and over each block.
        per_window(n), if given, adds the arguments that depend on the window's length: n = 1 for
        the steady window, BLOCKS for a block (a fifth of it)."""
        extra = per_window or (lambda n: ())
        a = self.analysis(fig, s, name, *args, *extra(1), *self.steady())
        for b in range(self.BLOCKS):
            self.analysis(fig, s, f"{name}-block{b + 1}", *args, *extra(self.BLOCKS), *self.steady_block(b))
        return a

    # Analyses used by several figures (one name <-> one set of arguments).
    def profiles(self, fig, s, blocks=False):
        if blocks:
            return self.blocked(fig, s, "profiles", "profiles")
        return self.analysis(fig, s, "profiles", "profiles", *self.steady())

    def energy(self, fig, s):
        return self.analysis(fig, s, "energy", "energy", "--steady-fraction",
                             self.conf["steady_fraction"])

    def stress(self, fig, s, wall, sensors="square:1.09", dt_tw=0.1, glued="include", blocks=False):
        """Stresses, PDFs and both n-fits on one wall; dt in units of T_w."""
        name = f"stress-{wall}-{sensors.replace(':', '')}-dt{fmt(dt_tw)}Tw"
        if glued != "include":
            name += "-noglued"
        args = ("stress", "--wall", wall, "--sensors", sensors, "--dt", f"={dt_tw}*Tw", "--glued", glued,
                "--fit", "both")
        if blocks:
            return self.blocked(fig, s, name, *args)
        return self.analysis(fig, s, name, *args, *self.steady())

    def profile_window(self, scene: Scene) -> float:
        w = self.conf["profile_window"]
        return w if w > 0 else scene.duration / self.conf["profile_windows"]

    def walls_read(self, scene: Scene) -> str:
        """output.log_walls of a scene's run: the walls its analyses and fits read (--wall of
        stress, nfit, widths, corr and fit bagnold), in the engine's order, or none. Observation
        only: the trajectory, and so the scene, are the same whichever walls are logged."""
        walls = set()
        for a in self.analyses.values():
            if a.scene == scene.id and a.args and a.args[0] in ("stress", "nfit", "widths", "corr"):
                walls.add(a.args[a.args.index("--wall") + 1] if "--wall" in a.args else "bottom")
        for f in self.fits.values():
            if scene.id in f.scenes and f.kind == "bagnold":
                walls.add(f.args[f.args.index("--wall") + 1] if "--wall" in f.args else "bottom")
        order = ("top", "bottom", "inner", "outer")
        return ",".join(w for w in order if w in walls) or "none"

    def sim_sets(self, scene: Scene) -> list[tuple[str, str]]:
        """All --set overrides of a simulation: the scene's plus the scale's output settings."""
        window = self.profile_window(scene)
        dt = min(scene.wall_period / 10, window)
        start = [("init.from", self.run_dir(scene.start))] if scene.start else []
        if scene.snapshots:
            start.append(("output.snapshot_dt", fmt(scene.duration / scene.snapshots)))
        return list(scene.sets) + start + [
            ("output.profile_window", fmt(window)),
            ("output.profile_dt", fmt(dt)),
            ("run.checkpoint_wall", fmt(self.conf["checkpoint_wall"])),
            ("output.log_walls", self.walls_read(scene)),
        ]


# --------------------------------------------------------------------------------------------
# The recipes. Each builder fills fig.groups and registers the scenes and analyses it reads.

BUILDERS = {}


def recipe(label):
    def deco(fn):
        BUILDERS[label] = fn
        return fn
    return deco


FOUR = (("a", "fixed bottom, glued"), ("b", "fixed bottom, no glued"),
        ("c", "oscillating, glued"), ("d", "oscillating, no glued"))


def typical_four(R: Registry, prefix="gb"):
    """The four boundary conditions of gb / wide_01 (duration from that recipe's parameters)."""
    p = R.conf["recipes"][prefix]
    return [(k, R.scene(f"{prefix}/{k}.ini", p["duration"]), t) for k, t in FOUR]


def four_profiles(R, fig, prefix, blocks=False):
    fig.groups["runs"] = []
    for k, s, t in typical_four(R, prefix):
        fig.groups["runs"].append(Entry(k, s.id, t))
        R.profiles(fig, s, blocks)
        R.energy(fig, s)


@recipe("gb")
def _gb(R, fig):
    four_profiles(R, fig, "gb", blocks=True)
    # nu with each sphere counted in its centre's bin (the paper's "all particles are binned"),
    # beside the online profiles' exact volumes: re-binned from snapshots of the steady range.
    for e in fig.groups["runs"]:
        s = R.scenes[e.scene]
        s.snapshots = max(s.snapshots, 100)
        R.blocked(fig, s, "profiles-centre", "profiles", "--source", "snapshots", "--binning", "centre")


@recipe("wide_01")
def _wide(R, fig):
    four_profiles(R, fig, "wide_01", blocks=True)
    # Second row: y profiles inside each of the five cylindrical shells, re-binned from snapshots
    # (the steady range's joint (y bin, shell) profiles, docs/analysis.md).
    for e in fig.groups["runs"]:
        s = R.scenes[e.scene]
        s.snapshots = max(s.snapshots, 200)
        R.blocked(fig, s, "profiles-shells", "profiles", "--source", "snapshots", "--ybins", "10", "--rbins", "5")


def _v_sweep(R, fig, ini, p, group="runs", **extra):
    fig.groups[group] = []
    out = []
    for V in p["V"]:
        s = R.scene(ini, R.strain_duration(p, V), top__omega=V, **extra)
        fig.groups[group].append(Entry(f"V={fmt(V)}", s.id, f"V = {fmt(V)} rad/s"))
        out.append(s)
    return out


@recipe("bnosh1")
def _bnosh1(R, fig):
    for s in _v_sweep(R, fig, "bnosh1/elastic.ini", fig.params):
        R.profiles(fig, s)
        R.energy(fig, s)


@recipe("bnosh3")
def _bnosh3(R, fig):
    scenes = _v_sweep(R, fig, "bnosh1/elastic.ini", fig.params)
    for s in scenes:
        R.energy(fig, s)
    R.fit(fig, "bnosh3-te", "te", scenes, "--steady-fraction", R.conf["steady_fraction"])


# The elastic cells that collapse inelastically against the outer cylinder within the paper's
# durations (a particle pressed against the wall hits it 10^5 times at ever shorter intervals):
# (top, bottom) wall friction -> the time it happened. They run with the TC model (no dissipation
# within 1 us of a particle's previous contact), the engine's remedy. docs/validation.md, "The
# paper scale".
TC_WALL_MU = {(0.6, 0.6): 61.2, (0.7, 0.7): 97.4, (0.45, 0.25): 115.3}


def _elastic_scene(R, duration, mu_top, mu_bottom, **sets):
    """The elastic cell (bnosh1/elastic.ini) with these wall frictions (bnosh4, bnosh5, mu0.45, nosh)."""
    tc = {"run__tc": 1e-6} if (mu_top, mu_bottom) in TC_WALL_MU else {}
    return R.scene("bnosh1/elastic.ini", duration, top__mu=mu_top, bottom__mu=mu_bottom, **sets, **tc)


def _wall_mu_scene(R, mu, duration):
    """The elastic cell with friction mu on both walls."""
    return _elastic_scene(R, duration, mu, mu)


def _mu_sweep(R, p):
    return [(mu, _wall_mu_scene(R, mu, p["duration"])) for mu in p["mu"]]


@recipe("bnosh4")
def _bnosh4(R, fig):
    p = fig.params
    t0, t1 = p["meta_window"]
    fig.groups["runs"] = []
    scenes = []
    for mu, s in _mu_sweep(R, p):
        fig.groups["runs"].append(Entry(f"mu={fmt(mu)}", s.id, f"$\\mu_w$ = {fmt(mu)}"))
        scenes.append(s)
        R.energy(fig, s)
        R.profiles(fig, s)
        R.analysis(fig, s, "profiles-meta", "profiles", "--from", t0, "--to", t1)
    R.fit(fig, "bnosh4-transition", "transition", scenes, "--x", "top.mu",
          "--steady-fraction", R.conf["steady_fraction"])


@recipe("bnosh5")
def _bnosh5(R, fig):
    p4 = R.conf["recipes"]["bnosh4"]
    fig.groups["runs"] = []
    for mu in fig.params["mu"]:
        s = _wall_mu_scene(R, mu, p4["duration"])
        fig.groups["runs"].append(Entry(f"mu={fmt(mu)}", s.id, f"$\\mu_w$ = {fmt(mu)}"))
        R.energy(fig, s)


@recipe("mu0.45")
def _mu045(R, fig):
    p = fig.params
    fig.groups["V"], fig.groups["mu_bottom"] = [], []
    for V in p["V"]:
        s = R.scene("bnosh1/elastic.ini", p["duration"], top__omega=V, top__mu=0.45, bottom__mu=0.45)
        fig.groups["V"].append(Entry(f"V={fmt(V)}", s.id, f"V = {fmt(V)} rad/s"))
        R.energy(fig, s)
    for mb in p["mu_bottom"]:
        s = _elastic_scene(R, p["duration"], 0.45, mb)
        fig.groups["mu_bottom"].append(Entry(f"mub={fmt(mb)}", s.id, f"$\\mu_w$(bottom) = {fmt(mb)}"))
        R.energy(fig, s)


@recipe("nosh")
def _nosh(R, fig):
    p = fig.params
    for group, key, sym in (("epsilon", "epsilon", r"$\epsilon_w$"), ("beta0", "beta0", r"$\beta_{0w}$"),
                            ("mu", "mu", r"$\mu_w$")):
        fig.groups[group] = []
        for v in p[key]:
            s = (_wall_mu_scene(R, v, p["duration"]) if key == "mu" else
                 R.scene("bnosh1/elastic.ini", p["duration"], **{f"top__{key}": v, f"bottom__{key}": v}))
            fig.groups[group].append(Entry(f"{key}={fmt(v)}", s.id, f"{sym} = {fmt(v)}"))
            R.profiles(fig, s)
            R.energy(fig, s)


@recipe("bsh")
def _bsh(R, fig):
    p = fig.params
    fig.groups["A"], fig.groups["omega"] = [], []
    for A in p["A"]:
        s = R.scene("gb/d.ini", p["duration"], bottom__amplitude=A)
        fig.groups["A"].append(Entry(f"A={fmt(A)}", s.id, f"A = {fmt(A)} ⟨d⟩"))
    for w in p["omega"]:
        s = R.scene("gb/d.ini", p["duration"], bottom__angular_frequency=w)
        fig.groups["omega"].append(Entry(f"w={fmt(w)}", s.id, f"f = {w / (2 * math.pi):.1f} Hz"))
    for e in fig.groups["A"] + fig.groups["omega"]:
        s = R.scenes[e.scene]
        R.profiles(fig, s)
        R.energy(fig, s)


@recipe("bsw")
def _bsw(R, fig):
    d = fig.params["duration"]
    fig.groups["runs"] = []
    for k, ini, text in (("a", "gb/d.ini", r"typical: $\epsilon_s$ = 0.9, $\mu_s$ = 0.1"),
                         ("b", "bsw/b.ini", r"elastic, smooth: $\epsilon_s$ = 1, $\mu_s$ = 0"),
                         ("c", "bsw/c.ini", r"very frictional: $\epsilon_s$ = 0.6, $\mu_s$ = 0.5"),
                         ("d", "bsw/d.ini", r"reduced elasticity: $\epsilon_s$ = 0.6, $\mu_s$ = 0.1")):
        s = R.scene(ini, d)
        fig.groups["runs"].append(Entry(k, s.id, text))
        R.profiles(fig, s)
        R.energy(fig, s)


def _four_stresses(R, fig):
    fig.groups["runs"] = []
    for k, s, t in typical_four(R):
        fig.groups["runs"].append(Entry(k, s.id, t))
        R.stress(fig, s, "top", blocks=True)
        R.stress(fig, s, "bottom", blocks=True)


@recipe("forces_1")
def _forces1(R, fig):
    _four_stresses(R, fig)


@recipe("forces_2")
def _forces2(R, fig):
    _four_stresses(R, fig)


@recipe("rms1")
def _rms1(R, fig):
    p = fig.params
    (k, s, t), = [x for x in typical_four(R) if x[0] == "a"]
    fig.groups["runs"] = [Entry(k, s.id, t)]
    R.analysis(fig, s, "widths-bottom", "widths", "--wall", "bottom", "--sectors", p["sectors"],
               "--dts", p["dts"], "--threads", "0", *R.steady(), threads=2)


@recipe("time_sig")
def _time_sig(R, fig):
    lag = fig.params["max_lag"]
    fig.groups["runs"] = []
    for k, s, t in typical_four(R):
        fig.groups["runs"].append(Entry(k, s.id, t))
        R.stress(fig, s, "bottom")
        # Over the steady window and its blocks (validate.py's errors), each at most the lags its
        # window holds (the blocks reach the whole window's at the paper scale).
        f = R.conf["steady_fraction"]
        R.blocked(fig, s, "corr-bottom", "corr", "--wall", "bottom", "--sensors", "square:1.09", "--dt", "=0.1*Tw",
                  per_window=lambda n: ("--max-lag", f"=min({lag}, 0.45*(T-T0)*{f}/{n})"))
        if k == "b":
            # the inset of (b): the correlations on a ten times longer time scale
            R.analysis(fig, s, "corr-bottom-long", "corr", "--wall", "bottom", "--sensors", "square:1.09",
                       "--dt", "=0.1*Tw", "--max-lag",
                       f"=min({10 * lag}, 0.45*(T-T0)*{R.conf['steady_fraction']})", *R.steady())


def _cp_scene(R, duration, V=10):
    return R.scene("f_base_02/cp.ini", duration, top__omega=V)


@recipe("f_base_02")
def _f_base_02(R, fig):
    d = fig.params["duration"]
    cp = _cp_scene(R, d)
    cv = R.scene("gb/a.ini", d)
    fig.groups["runs"] = [Entry("cp", cp.id, "CP"), Entry("cv", cv.id, "CV")]
    for s in (cp, cv):
        R.stress(fig, s, "bottom", sensors="wall", dt_tw=0.04, blocks=True)


@recipe("f_03")
def _f_03(R, fig):
    cp = _cp_scene(R, R.conf["recipes"]["f_base_02"]["duration"])
    fig.groups["runs"] = [Entry("cp", cp.id, "CP, glued particles, no oscillations")]
    R.stress(fig, cp, "top")
    R.stress(fig, cp, "bottom")


def _cp_sweep(R, fig):
    p = fig.params
    fig.groups["runs"] = []
    out = []
    for V in p["V"]:
        s = _cp_scene(R, R.strain_duration(p, V), V)
        fig.groups["runs"].append(Entry(f"V={fmt(V)}", s.id, f"V = {fmt(V)} rad/s"))
        out.append(s)
    return out


@recipe("cp_bw")
def _cp_bw(R, fig):
    _cp_sweep(R, fig)


@recipe("bagnold01")
def _bagnold01(R, fig):
    scenes = _cp_sweep(R, fig)
    for s in scenes:
        R.profiles(fig, s)
        R.energy(fig, s)
        # (c): the whole bottom wall's stress every dtau = T_w/25, whose double peak about the
        # prescribed stress the paper explains by the controller's alternating wall velocity
        R.stress(fig, s, "bottom", sensors="wall", dt_tw=0.04)
    R.fit(fig, "bagnold01-cp", "cp", scenes, "--steady-fraction", R.conf["steady_fraction"])


@recipe("cv")
def _cv(R, fig):
    p = fig.params
    first = None
    typical = None
    for item in p["nu"]:
        # an entry is a volume fraction, or {nu: ..., V: ..., strain: ...} overriding the sweep
        # (the dense cell costs several times more per simulated second)
        q = dict(p, **item) if isinstance(item, dict) else dict(p, nu=item)
        nu = q["nu"]
        if first is None:
            # the other volume fractions start from the typical configuration (V = 10 at the
            # first nu) with the cell's height adjusted, as the paper's nu = 50 % state
            first = nu
            typical = R.scene("gb/a.ini", R.strain_duration(q, 10), top__omega=10, cell__nu=nu)
        group = f"nu={fmt(nu)}"
        fig.groups[group] = []
        scenes = []
        for V in q["V"]:
            s = R.scene("gb/a.ini", R.strain_duration(q, V), start=None if nu == first else typical,
                        top__omega=V, cell__nu=nu)
            fig.groups[group].append(Entry(f"V={fmt(V)}", s.id, f"V = {fmt(V)} rad/s"))
            scenes.append(s)
            if nu == first:
                R.profiles(fig, s)
                R.energy(fig, s)
                R.stress(fig, s, "bottom", sensors="wall", dt_tw=0.04)  # as bagnold01 (c), to compare
        R.fit(fig, f"cv-bagnold-nu{fmt(nu)}", "bagnold", scenes, "--wall", "bottom",
              "--steady-fraction", R.conf["steady_fraction"])


@recipe("gb_conf")
def _gb_conf(R, fig):
    d = fig.params["duration"]
    fig.groups["runs"] = [Entry("a", R.scene("gb_conf/typical.ini", d).id, "typical, 100 glued"),
                          Entry("b", R.scene("gb_conf/wide.ini", d).id, "wide, 250 glued")]


@recipe("fsensors")
def _fsensors(R, fig):
    s = R.scene("gb_conf/typical.ini", fig.params["duration"])
    fig.groups["runs"] = [Entry("a", s.id, "typical cell")]
    # The whole run, as before the analyses' default became the steady window (the last quarter).
    whole = ("--from", "=T0", "--to", "=T")
    R.analysis(fig, s, "sensors-square", "stress", "--wall", "bottom", "--sensors", "square:1.09",
               "--no-series", *whole)
    R.analysis(fig, s, "sensors-sector", "stress", "--wall", "bottom", "--sensors",
               f"sector:{fig.params['sectors']}", "--no-series", *whole)


# --------------------------------------------------------------------------------------------
# Expressions in analysis arguments (evaluated by analyze.py with the run's T0, T and Tw).

_EXPR = re.compile(r"^[0-9eE+\-*/(). ,TwminaxT0]*$")


def eval_arg(arg: str, T0: float, T: float, Tw: float) -> str:
    if not arg.startswith("="):
        return arg
    expr = arg[1:]
    if not _EXPR.match(expr):
        raise ValueError(f"analysis argument {arg}: only numbers, T0, T, Tw, min, max allowed")
    v = eval(expr, {"__builtins__": {}}, {"T0": T0, "T": T, "Tw": Tw, "min": min, "max": max})
    return repr(float(v))
