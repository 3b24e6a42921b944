"""Self-describing files (docs/run-file.md, "Storage details"; docs/analysis-results.md, "The result file"), run by
tests/test_units.cpp under /usr/bin/python3 on the files it made:

  check_units.py WORK

  * every dataset of every run file and result file has a non-empty `units` attribute, and every
    object's attributes (the dimension scales' own and `units` excepted) are exactly the keys of
    its `attribute_units`, each with non-empty units;
  * /log/walls/wall is an HDF5 enumeration naming 0 top, 1 bottom, 2 inner, 3 outer;
  * each table's time column is the dimension scale of the table's other columns;
  * the first rows of /series, /snapshots are the initial state: at t_start, before any event
    (no events, collisions, work or dissipation yet), and the snapshot there is the state the
    series row describes (its kinetic energy).
"""
import glob
import json
import os
import sys

import h5py
import numpy as np

work = sys.argv[1]
RESERVED = {"units", "attribute_units", "CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST", "DIMENSION_LABELS"}
failures = []


def fail(msg):
    failures.append(msg)


def check_units(path):
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            where = f"{os.path.basename(path)}:/{name}"
            if isinstance(obj, h5py.Dataset):
                u = obj.attrs.get("units")
                if u is None or (isinstance(u, bytes) and not u) or (isinstance(u, str) and not u.strip()):
                    fail(f"{where}: no units")
            names = {k for k in obj.attrs.keys() if k not in RESERVED}
            table = obj.attrs.get("attribute_units")
            described = json.loads(table) if table is not None else {}
            if set(described) != names:
                fail(f"{where}: attributes {sorted(names)} but attribute_units has {sorted(described)}")
            for k, u in described.items():
                if not isinstance(u, str) or not u.strip():
                    fail(f"{where}: attribute {k} has empty units")
        visit("", f)
        f.visititems(visit)


runs = sorted(glob.glob(os.path.join(work, "*", "run.h5")))
results = sorted(glob.glob(os.path.join(work, "results", "*.h5")))
assert len(runs) >= 3 and len(results) >= 8, (runs, results)
for p in runs + results:
    check_units(p)

for p in runs:
    with h5py.File(p, "r") as f:
        name = os.path.relpath(p, work)
        wall = f["log/walls/wall"]
        labels = h5py.check_enum_dtype(wall.dtype)
        if labels != {"top": 0, "bottom": 1, "inner": 2, "outer": 3}:
            fail(f"{name}: /log/walls/wall is not the walls' enumeration: {labels}")
        tables = {"log/walls": "t", "series": "t", "controller": "t", "snapshots": "t", "profiles": "t_from"}
        for group, scale in tables.items():
            g = f[group]
            for k, ds in g.items():
                if k == scale or k in ("d", "y_edges", "r_edges"):
                    continue
                attached = [s.name for s in ds.dims[0].values()]
                if attached != [f"/{group}/{scale}"]:
                    fail(f"{name}: /{group}/{k}: dimension 0 has scales {attached}, expected /{group}/{scale}")
        t0 = float(f.attrs["t_start"])
        s = f["series"]
        if len(s["t"]) == 0 or s["t"][0] != t0:
            fail(f"{name}: /series starts at {s['t'][:1]}, not t_start = {t0}")
        else:
            for k in ("events", "collisions_pp", "collisions_wall", "work_top", "work_bottom", "dissipated_pp"):
                if s[k][0] != 0:
                    fail(f"{name}: /series/{k}[0] = {s[k][0]}: the first row is not the state before any event")
        if "r" in f["snapshots"]:
            snap = f["snapshots"]
            if snap["t"][0] != t0:
                fail(f"{name}: /snapshots starts at {snap['t'][0]}, not t_start = {t0}")
            else:
                d = snap["d"][()]
                v = snap["v"][0]
                ke = 0.5 * np.sum(np.pi / 6 * d ** 3 * np.sum(v * v, axis=1))
                if not np.isclose(ke, s["ke_trans"][0], rtol=1e-12):
                    fail(f"{name}: snapshot 0's kinetic energy {ke} is not series row 0's {s['ke_trans'][0]}")

if failures:
    print("\n".join(failures))
    sys.exit(1)
print(f"units: {len(runs)} run files and {len(results)} result files described; ok")
