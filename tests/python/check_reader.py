"""Checks of the Python reader python/shearcell (docs/python.md) against the programs, run by
tests/test_python_reader.cpp with /usr/bin/python3 (Debian's numpy and h5py):

    check_reader.py PYTHONDIR BINDIR WORKDIR

WORKDIR holds what the C++ test made: scene.ini, sets.txt (the run's --set overrides, one a
line), run/ (the run), info.json (`shearcell info run --json`), stress.h5 and stress.json (a
`shearcell-analyze stress` result and its --summary json), energy.h5, failed.h5 (a result
recorded as failed, as recipes/analyze.py --allow-failure writes it) and empty.ini. Prints one
line per check group and "ok" at the end; an assertion names what disagreed.
"""
import json
import math
import os
import subprocess
import sys

PYTHONDIR, BINDIR, WORK = sys.argv[1:4]
sys.path.insert(0, PYTHONDIR)

import h5py  # noqa: E402
import numpy as np  # noqa: E402

import shearcell  # noqa: E402
from shearcell import RunFileError, load_result, open_run  # noqa: E402

SHEARCELL = os.path.join(BINDIR, "shearcell")
RUN = os.path.join(WORK, "run")


def program(*args):
    p = subprocess.run([SHEARCELL, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, f"shearcell {' '.join(args)}: exit {p.returncode}: {p.stderr}"
    return p.stdout


def raises(exc, fn, *args, fragment=""):
    try:
        fn(*args)
    except exc as e:
        assert fragment in str(e), f"{fn.__name__}{args}: {e!r} lacks {fragment!r}"
        assert "\n" not in str(e), f"{fn.__name__}{args}: more than one line: {e!r}"
        return
    raise AssertionError(f"{fn.__name__}{args}: no {exc.__name__}")


def same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    assert a.dtype == b.dtype, f"{what}: dtype {a.dtype} != {b.dtype}"
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"{what}: values differ"


# ------------------------------------------------------------------ the run against `shearcell info`
info = json.load(open(os.path.join(WORK, "info.json")))
run = open_run(RUN)
assert open_run(os.path.join(RUN, "run.h5")).lengths == run.lengths
assert run.t_start == info["t_start"] and run.t_end == info["time"], (run.t_start, run.t_end, info)
assert run.header["n_particles"] == info["particles"] and run.header["geometry"] == info["geometry"]
assert run.header["program_version"] == info["program_version"]
assert run.header["format_version"] == info["format_version"] == shearcell.run.FORMAT_VERSION
for name, key in (("walls", "wall_log_length"), ("series", "series_length"), ("profiles", "profile_windows"),
                  ("snapshots", "snapshots"), ("controller", "controller_length")):
    assert run.lengths[name] == info[key], f"{name}: {run.lengths[name]} rows, info says {info[key]}"
    assert info[key] > 0, f"the test's run has no {name} rows"
assert run.header_units["wall_period"] == "s" and run.header_units["r_inner"] == "<d>"
print("run: header and lengths as shearcell info")

# ------------------------------------------------------------------ every table against the raw datasets
with h5py.File(os.path.join(RUN, "run.h5"), "r", locking=False) as f:
    for name, group in shearcell.run.GROUPS.items():
        table = run.table(name)
        g = f[group]
        assert set(table) == {k for k in g if isinstance(g[k], h5py.Dataset)}, f"{group}: {sorted(table)}"
        assert table.rows == run.lengths[name]
        for k, ds in g.items():
            want = ds.asstr()[()] if h5py.check_string_dtype(ds.dtype) else ds[()]
            same(table[k], want, f"{group}/{k}")
            assert table.units[k] == ds.attrs["units"], f"{group}/{k}: units {table.units[k]!r}"
            assert table.units[k], f"{group}/{k}: no units"
        reserved = {"attribute_units", "CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST"}
        assert table.attrs == {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()
                               if k not in reserved}
    # the header's units are the file's own (attribute_units)
    assert run.header_units == json.loads(f.attrs["attribute_units"]), run.header_units
    walls = f["/log/walls"]
    # a slice of the wall log, some of its columns
    w = run.walls(["t", "jy"], start=5, stop=17)
    assert set(w) == {"t", "jy"} and w.rows == 12
    same(w["t"], walls["t"][5:17], "walls t[5:17]")
    same(w["jy"], walls["jy"][5:17], "walls jy[5:17]")
    assert run.walls(["t"], start=-3, stop=10 ** 12)["t"].shape == (run.lengths["walls"],)
    # snapshots: k in [start, stop) of the growing datasets, the fixed diameters whole
    s = run.snapshots(start=1, stop=3)
    same(s["r"], f["/snapshots/r"][1:3], "snapshots r[1:3]")
    same(s["d"], f["/snapshots/d"][()], "snapshots d")
    assert s.units["v"] == "<d>/s" and s.units["w"] == "rad/s"
    p = run.profiles(["y_nu", "y_edges"])
    assert p["y_nu"].shape == (run.lengths["profiles"], len(p["y_edges"]) - 1)
    assert run.glued().rows == len(f["/glued/d"]) == run.config.integer("top.glued") > 0
    assert run.series(["t"]).units["t"] == "s" and run.controller(["sigma"]).units["sigma"] == "rho_s <d>^2/s^2"
    config_text = f.attrs["config"]
    config_text = config_text.decode() if isinstance(config_text, bytes) else config_text
raises(KeyError, run.table, "nonsense", fragment="nonsense")
raises(KeyError, run.walls, ["t", "nonsense"], fragment="/log/walls/nonsense")
print("run: every table as the raw datasets, with their units")

# ------------------------------------------------------------------ the configuration
sets = [line for line in open(os.path.join(WORK, "sets.txt")).read().splitlines() if line]
resolved = json.loads(program("config", os.path.join(WORK, "scene.ini"), *[f"--set={s}" for s in sets], "--json"))
assert run.config.text == config_text == resolved["ini"], "the stored config is not what `shearcell config` resolves"
assert dict(run.config) == resolved["config"], {k: (v, resolved["config"].get(k)) for k, v in run.config.items()
                                                if resolved["config"].get(k) != v}
assert list(run.config) == list(resolved["config"]), "key order"
assert run.wall_period == resolved["derived"]["wall_period"]["value"] == run.header["wall_period"]
assert run.config.real("bottom.angular_frequency") == run.header["bottom_angular_frequency"]
assert run.config.integer("particles.n") == run.header["n_particles"]
assert resolved["files"] == [os.path.join(WORK, "scene.ini"), os.path.join(WORK, "base.ini")], resolved["files"]
for s in sets:
    key, value = s.split("=", 1)
    assert float(run.config[key]) == float(value), (key, run.config[key], value)
print("run: config as `shearcell config --json` of the same INI and overrides")

# ------------------------------------------------------------------ keys --json and the defaults
keys = json.loads(program("keys", "--json"))
assert keys["program_version"] == info["program_version"]
table = {k["name"]: k for k in keys["keys"]}
assert len(table) == len(keys["keys"]) > 50
assert set(k for k in table) - set(run.config) == {k for k in table if k.startswith("side.")}, \
    "keys --json and the stored configuration name different keys (but the side.* aliases)"
# the text table: name, unit and default columns where the header puts them
text = program("keys").splitlines()
header = text[0]
cols = [header.index(c) for c in ("unit", "default", "range")]
for line in text[1:]:
    name, unit, default = (line[:cols[0]].strip(), line[cols[0]:cols[1]].strip(), line[cols[1]:cols[2]].strip())
    assert table[name]["unit"] == unit and table[name]["default"] == default, (name, unit, default, table[name])
assert len(text) - 1 == len(table)
# the defaults: an empty configuration resolves to them, but for the derived ones (0 = from T_w)
defaults = json.loads(program("config", os.path.join(WORK, "empty.ini"), "--json"))
tw = defaults["derived"]["wall_period"]["value"]
assert np.isclose(tw, 2 * np.pi / float(table["bottom.angular_frequency"]["default"]), rtol=1e-15, atol=0)
# the derived defaults (docs/config.md, "Derived defaults")
derived = {"bottom.dtau": tw / 25, "output.series_dt": tw / 10, "output.profile_dt": tw / 10,
           "bottom.vmax": 1 / (tw / 25) / 1000}
for name, value in defaults["config"].items():
    if name in derived:
        assert table[name]["default"] == "0" and np.isclose(float(value), derived[name], rtol=1e-14, atol=0), \
            (name, value, derived[name])
    else:
        assert value == table[name]["default"], (name, value, table[name]["default"])
print("keys --json: as the text table; config --json of an empty file: the defaults")

# ------------------------------------------------------------------ analysis results
res = load_result(os.path.join(WORK, "stress.h5"))
summary = json.load(open(os.path.join(WORK, "stress.json")))
assert res.failed is None
assert res.attrs[""]["format"] == "shearcell-analysis" and res.attrs[""]["subcommand"] == "stress"
with h5py.File(os.path.join(WORK, "stress.h5"), "r") as f:
    names = []
    f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    assert sorted(res) == sorted(names) and "stress/sigma_n" in res and "pdf/normal/density" in res
    for n in names:
        same(res[n], f[n][()], n)
n_windows = res.attrs["parameters"]["n_windows"]
assert res["stress/sigma_n"].shape == (summary["n_sensors"], summary["n_windows"]) == (124, n_windows)
# every number of the summary that the result file holds too, to the bit (the JSON's numbers are
# shortest round-trip decimals; a float's sign too, for 0)
held = {**{k: res.attrs["parameters"][k] for k in ("t_from", "dt", "n_windows")}, **res.attrs["summary"]}
common = [k for k in summary if k in held and isinstance(summary[k], (int, float))]
assert {"mean_sigma_n", "width", "zero_fraction", "mean_contacts", "t_from", "dt"} <= set(common), common
for k in common:
    assert summary[k] == held[k] and math.copysign(1, summary[k]) == math.copysign(1, held[k]), (k, held[k], summary[k])
assert res.units["stress/sigma_n"] == "rho_s <d>^2/s^2" and set(res.units) == set(names)
assert res.attribute_units["summary"]["mean_sigma_n"] == "rho_s <d>^2/s^2"
assert res.attribute_units[""]["command_line"] == "text"
energy = load_result(os.path.join(WORK, "energy.h5"))
assert energy.attrs[""]["subcommand"] == "energy" and energy["energy/t"].shape == energy["energy/scaled_energy"].shape
failed = load_result(os.path.join(WORK, "failed.h5"))
assert failed.failed == "shearcell-analyze: no transition" and len(failed) == 0
raises(RunFileError, load_result, os.path.join(RUN, "run.h5"), fragment="not a shearcell-analyze result")
raises(RunFileError, load_result, os.path.join(WORK, "missing.h5"), fragment="missing.h5")
raises(RunFileError, open_run, os.path.join(WORK, "stress.h5"), fragment="not a shearcell run file")
raises(RunFileError, open_run, os.path.join(WORK, "missing"), fragment="no such run file")
raises(RunFileError, open_run, os.path.join(WORK, "scene.ini"), fragment="scene.ini")
print("load_result: every dataset and attribute, the summary as --summary json; foreign files refused")
print("ok")
