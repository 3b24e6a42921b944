"""A shearcell run and the analyzer's results as numpy arrays with their units.

    from shearcell import open_run, load_result
    run = open_run("results/smoke/runs/gb-a")   # a run directory or its run.h5, also while it runs
    run.config["top.omega"]                     # '10': every key, as the run file stores it
    run.config.real("top.omega")                # 10.0
    run.header["wall_period"], run.header_units["wall_period"]      # 0.0273..., 's'
    s = run.series()                            # s["t"], s.units["t"] == "s"
    w = run.walls(["t", "jy"], stop=1000)       # the first 1000 wall collisions
    res = load_result("results/smoke/analysis/gb-a/stress-top-square1.09-dt0.1Tw.h5")
    res["pdf/normal/density"], res.attrs["summary"]["width"]

Consistency with a live writer (docs/python.md): open_run reads the header, the configuration and
the length of every table inside one open_run_file lock, i.e. as of one flush of the writer. Each
table is read later, in a lock of its own, up to the lengths seen then: rows below them never
change (the writer appends; a resume cuts back to a checkpoint and writes the same rows again, bit
for bit), so all the arrays of one Run belong to its t_end however much the writer has added since.
Call open_run again to see more.
"""
import collections.abc
import json
import os

import h5py
import numpy as np

from .live import open_run_file

# The run-file format this reader knows (docs/run-file.md).
FORMAT_VERSION = 1

# Units of the root attributes (docs/run-file.md, "Root attributes"; "" for text).
# Units of the root attributes of run files written before they carried them (attribute_units).
HEADER_UNITS = {
    "format_version": "1", "program_version": "", "config": "", "geometry": "enum",
    "n_particles": "count", "r_inner": "<d>", "r_outer": "<d>", "height": "<d>", "y_top": "<d>",
    "box": "<d>", "top_omega": "rad/s", "bottom_omega": "rad/s", "bottom_mode": "enum",
    "bottom_amplitude": "<d>", "bottom_angular_frequency": "rad/s", "bottom_phase": "rad",
    "wall_period": "s", "t_start": "s", "t_end": "s",
}

# The groups of a run file, by the name its Run method has.
GROUPS = {"walls": "/log/walls", "series": "/series", "controller": "/controller",
          "profiles": "/profiles", "snapshots": "/snapshots", "glued": "/glued"}


class RunFileError(Exception):
    """A file that is not a shearcell run or result file this reader knows (one line)."""


def _value(v):
    """An HDF5 attribute as Python: str for text, int/float for scalars, numpy for arrays."""
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray):
        return v if v.ndim else v.item()
    if isinstance(v, np.generic):
        return v.item()
    return v


# Attributes that describe the others (units) or belong to HDF5's dimension scales.
_RESERVED = {"attribute_units", "CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST", "DIMENSION_LABELS"}


def _attrs(obj):
    return {k: _value(v) for k, v in obj.attrs.items() if k not in _RESERVED}


def _attribute_units(obj):
    """The units of obj's attributes (its attribute_units, a JSON object), or {}."""
    text = obj.attrs.get("attribute_units")
    return json.loads(_value(text)) if text is not None else {}


def _read(ds, rows=()):
    """A dataset's values (rows: a slice of a growing one); text as str."""
    if h5py.check_string_dtype(ds.dtype) is not None:
        ds = ds.asstr()
    return ds[rows]


class Config(collections.abc.Mapping):
    """The resolved configuration a run file stores: "section.key" -> the value's text, for every
    key (the engine writes them all, derived defaults filled in: docs/config.md). `text` is the
    stored INI itself; real() and integer() read a value as a number."""

    def __init__(self, text, where="config"):
        self.text = text
        self._values = {}
        section = None
        for number, line in enumerate(text.splitlines(), 1):
            s = line.split("#", 1)[0].strip()   # as the engine reads it back (docs/config.md)
            if not s:
                continue
            if s.startswith("[") and s.endswith("]"):
                section = s[1:-1].strip()
                continue
            key, eq, value = s.partition("=")
            if not eq or section is None:
                raise RunFileError(f"{where}: line {number}: {line!r} is not a key = value of a [section]")
            self._values[f"{section}.{key.strip()}"] = value.strip()

    def __getitem__(self, key):
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def real(self, key):
        return float(self._values[key])

    def integer(self, key):
        return int(self._values[key])

    def __repr__(self):
        return f"Config({self._values!r})"


class Table(dict):
    """The datasets of one group: name -> numpy array. Growing datasets (one row per record) are
    cut to the table's length, `rows`; fixed ones (e.g. /profiles/y_edges) are whole. `units`
    holds each dataset's units attribute, `attrs` the group's attributes."""

    def __init__(self, arrays, units, attrs, rows):
        super().__init__(arrays)
        self.units = units
        self.attrs = attrs
        self.rows = rows


def _growing(ds):
    return ds.maxshape and ds.maxshape[0] is None


def _lengths(f):
    """Rows of each table: the shortest of its growing datasets (a crash may leave them unequal;
    docs/run-file.md, Storage details); of /glued, whose datasets are fixed, the particles."""
    out = {}
    for name, path in GROUPS.items():
        g = f[path]
        ds = [g[k] for k in g if isinstance(g[k], h5py.Dataset) and g[k].ndim > 0]
        grow = [d.shape[0] for d in ds if _growing(d)]
        n = grow or [d.shape[0] for d in ds]
        out[name] = min(n) if n else 0
    return out


class Run:
    """One run file as of one flush of its writer (see the module's docstring)."""

    def __init__(self, path):
        if os.path.isdir(path):
            path = os.path.join(path, "run.h5")
        self.path = path
        if not os.path.exists(path):
            raise RunFileError(f"{path}: no such run file")
        try:
            with open_run_file(path) as f:
                header, self.lengths = self._check(f)
        except OSError as e:
            raise RunFileError(f"{path}: {e}") from e
        self.header = header
        units = self._header_units
        self.header_units = {k: units.get(k, HEADER_UNITS.get(k, "")) for k in header}
        self.config = Config(header["config"], f"{path}: config")

    def _check(self, f):
        """The header and the tables' lengths of the open file f, refusing a foreign one."""
        header = _attrs(f)
        self._header_units = _attribute_units(f)
        version = header.get("format_version")
        if version is None:
            raise RunFileError(f"{self.path}: not a shearcell run file (no format_version attribute)")
        if version != FORMAT_VERSION:
            raise RunFileError(f"{self.path}: run file format version {version}; this reader knows {FORMAT_VERSION}")
        missing = [g for g in GROUPS.values() if g not in f]
        if missing:
            raise RunFileError(f"{self.path}: not a shearcell run file (no group {missing[0]})")
        return header, _lengths(f)

    @property
    def t_start(self):
        return self.header["t_start"]

    @property
    def t_end(self):
        """Every table is complete up to this simulated time (s)."""
        return self.header["t_end"]

    @property
    def wall_period(self):
        return self.header["wall_period"]

    def table(self, group, columns=None, start=0, stop=None):
        """The datasets of `group` ("series" or "/series"), rows [start, stop) of the growing ones
        (default: all rows as of open_run); columns: the names to read (default every one)."""
        name = next((k for k, v in GROUPS.items() if group in (k, v)), None)
        if name is None:
            raise KeyError(f"{group}: not a group of a run file ({', '.join(GROUPS)})")
        rows = self.lengths[name]
        stop = rows if stop is None else min(max(stop, 0), rows)
        start = min(max(start, 0), stop)
        try:
            with open_run_file(self.path) as f:
                g = f[GROUPS[name]]
                names = [k for k in g if isinstance(g[k], h5py.Dataset)] if columns is None else list(columns)
                arrays, units = {}, {}
                for k in names:
                    if k not in g:
                        raise KeyError(f"{GROUPS[name]}/{k}: no such dataset in {self.path}")
                    ds = g[k]
                    arrays[k] = _read(ds, slice(start, stop) if _growing(ds) else ())
                    units[k] = _value(ds.attrs.get("units", ""))
                return Table(arrays, units, _attrs(g), stop - start)
        except OSError as e:
            raise RunFileError(f"{self.path}: {e}") from e

    def walls(self, columns=None, start=0, stop=None):
        """/log/walls: every wall collision in execution order (t, wall, glued, pid, d, x, y, z,
        jx, jy, jz, vb); rows [start, stop) of columns."""
        return self.table("walls", columns, start, stop)

    def series(self, columns=None):
        return self.table("series", columns)

    def controller(self, columns=None):
        return self.table("controller", columns)

    def profiles(self, columns=None):
        """/profiles: one row per window (t_from, t_to, n_samples, y_* and r_* [window, bin]) and
        the fixed y_edges, r_edges."""
        return self.table("profiles", columns)

    def snapshots(self, columns=None, start=0, stop=None):
        """/snapshots k in [start, stop): t [k], r, v, w [k, N, 3], and the fixed diameters d [N]."""
        return self.table("snapshots", columns, start, stop)

    def glued(self):
        return self.table("glued")

    def __repr__(self):
        return f"Run({self.path!r}, t = {self.t_start} ... {self.t_end} s)"


def open_run(path):
    """The run in directory `path` (its run.h5) or the run file `path`."""
    return Run(path)


class Result(dict):
    """A shearcell-analyze result: "group/name" -> numpy array for every dataset; `units` the
    units attribute of each dataset or group that has one; `attrs` the attributes of the root ("") and of
    every group and dataset that has some, by path."""

    def __init__(self, path, arrays, units, attrs, attribute_units):
        super().__init__(arrays)
        self.path = path
        self.units = units
        self.attrs = attrs
        self.attribute_units = attribute_units

    @property
    def failed(self):
        """The error line of a call recorded as failed (recipes/analyze.py --allow-failure), or None."""
        return self.attrs[""].get("failed")


# The analyzer's result format (docs/analysis-results.md, "The result file").
RESULT_FORMAT = "shearcell-analysis"
RESULT_FORMAT_VERSION = 1


def load_result(path):
    """Every dataset and attribute of a shearcell-analyze result file (small: read at once)."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise RunFileError(f"{path}: {e}") from e
    with f:
        root = _attrs(f)
        if "failed" not in root:
            if root.get("format") != RESULT_FORMAT:
                raise RunFileError(f"{path}: not a shearcell-analyze result (format {root.get('format')!r})")
            if root.get("result_format_version") != RESULT_FORMAT_VERSION:
                raise RunFileError(f"{path}: result format version {root.get('result_format_version')}; "
                                   f"this reader knows {RESULT_FORMAT_VERSION}")
        arrays, units, attrs, attribute_units = {}, {}, {"": root}, {"": _attribute_units(f)}

        def visit(name, obj):
            a = _attrs(obj)
            if isinstance(obj, h5py.Dataset):
                arrays[name] = _read(obj)
            if "units" in a:
                units[name] = a["units"]
            if a:
                attrs[name] = a
            if "attribute_units" in obj.attrs:
                attribute_units[name] = _attribute_units(obj)

        f.visititems(visit)
        return Result(path, arrays, units, attrs, attribute_units)
