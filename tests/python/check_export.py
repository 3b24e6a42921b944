"""Reads an export of `shearcell-analyze export --format ...` back with a reader of its own and
compares it with the run file's /snapshots (h5py), for tests/test_particle_export.cpp.

usage: check_export.py extxyz|lammps-ase|lammps-plain|vtu|walls OUT RUN.h5

Exit 0 and "ok ..." when every frame matches; 1 with the first difference; 3 with "skip: ..."
when the reader's Python package is not installed.
"""
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

TOL = 1e-8  # the text formats carry 10 significant digits; positions are below 100 <d>


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def skip(package, err):
    print(f"skip: {package} not installed ({err})")
    sys.exit(3)


def run_snapshots(path):
    with h5py.File(path, "r", locking=False) as f:
        s = f["/snapshots"]
        return (s["t"][:], s["d"][:], s["r"][:], s["v"][:], s["w"][:], dict(f.attrs))


def close(a, b, what, tol=TOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        fail(f"{what}: shape {a.shape} != {b.shape}")
    err = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) if a.size else 0.0
    if not err <= tol:
        fail(f"{what}: differs by {err:g} (relative)")


def ase_frames(out, fmt, snaps):
    """The frames ASE reads of `out`, one per snapshot, each with the run's N particles."""
    try:
        import ase.io
    except ImportError as e:
        skip("python3-ase", e)
    t, d = snaps[0], snaps[1]
    frames = ase.io.read(out, index=":", format=fmt)
    if len(frames) != len(t):
        fail(f"{len(frames)} frames, the run has {len(t)} snapshots")
    for k, a in enumerate(frames):
        if len(a) != len(d):
            fail(f"frame {k}: {len(a)} particles, expected {len(d)}")
    return frames


def check_extxyz(out, snaps):
    t, d, r, v, w, _ = snaps
    frames = ase_frames(out, "extxyz", snaps)
    for k, a in enumerate(frames):
        close(a.positions, r[k], f"frame {k} positions")
        close(a.arrays["radius"], 0.5 * d, f"frame {k} radius")
        close(a.arrays["diameter"], d, f"frame {k} diameter")
        close(a.arrays["velo"], v[k], f"frame {k} velocity")
        close(a.arrays["omega"], w[k], f"frame {k} spin")
        if list(a.arrays["id"]) != list(range(len(d))):
            fail(f"frame {k}: ids are not 0 ... N-1")
        if a.info.get("Time") != t[k]:
            fail(f"frame {k}: Time {a.info.get('Time')} != {t[k]}")
    return f"{len(frames)} frames of {len(d)} particles"


def check_lammps_ase(out, snaps):
    t, d, r, v, w, _ = snaps
    frames = ase_frames(out, "lammps-dump-text", snaps)
    for k, a in enumerate(frames):
        close(a.positions, r[k], f"frame {k} positions")
    return f"{len(frames)} frames of {len(d)} particles"


def check_lammps_plain(out, snaps):
    """An independent parser of the LAMMPS text dump: ITEM sections, columns by name."""
    t, d, r, v, w, _ = snaps
    lines = open(out).read().split("\n")
    i, k = 0, 0
    while i < len(lines) and lines[i].strip():
        time = None
        if lines[i] == "ITEM: TIME":
            time = float(lines[i + 1])
            i += 2
        if lines[i] != "ITEM: TIMESTEP" or int(lines[i + 1]) != k:
            fail(f"frame {k}: line {i}: expected ITEM: TIMESTEP {k}")
        if lines[i + 2] != "ITEM: NUMBER OF ATOMS":
            fail(f"frame {k}: no NUMBER OF ATOMS")
        n = int(lines[i + 3])
        if not lines[i + 4].startswith("ITEM: BOX BOUNDS"):
            fail(f"frame {k}: no BOX BOUNDS")
        box = [list(map(float, lines[i + 5 + a].split())) for a in range(3)]
        if not lines[i + 8].startswith("ITEM: ATOMS "):
            fail(f"frame {k}: no ATOMS")
        cols = lines[i + 8].split()[2:]
        rows = np.array([list(map(float, lines[i + 9 + j].split())) for j in range(n)])
        i += 9 + n
        c = {name: rows[:, j] for j, name in enumerate(cols)}
        if n != len(d) or time != t[k]:
            fail(f"frame {k}: {n} atoms at t = {time}, expected {len(d)} at {t[k]}")
        close(np.stack([c["x"], c["y"], c["z"]], 1), r[k], f"frame {k} positions")
        close(np.stack([c["vx"], c["vy"], c["vz"]], 1), v[k], f"frame {k} velocity")
        close(np.stack([c["omegax"], c["omegay"], c["omegaz"]], 1), w[k], f"frame {k} spin")
        close(c["radius"], 0.5 * d, f"frame {k} radius")
        close(c["diameter"], d, f"frame {k} diameter")
        if list(c["id"]) != list(range(n)):
            fail(f"frame {k}: ids are not 0 ... N-1")
        for a in range(3):
            if not (box[a][0] <= r[k][:, a].min() and r[k][:, a].max() <= box[a][1]):
                fail(f"frame {k}: a centre outside the box bounds {box[a]} along axis {a}")
        k += 1
    if k != len(t):
        fail(f"{k} frames, the run has {len(t)} snapshots")
    return f"{k} frames of {len(d)} particles"


def pvd_frames(out):
    root = ET.parse(out).getroot()
    return [(float(e.get("timestep")), os.path.join(os.path.dirname(out), e.get("file")))
            for e in root.iter("DataSet")]


def check_vtu(out, snaps):
    try:
        import meshio
    except ImportError as e:
        skip("python3-meshio", e)
    t, d, r, v, w, _ = snaps
    frames = pvd_frames(out)
    if len(frames) != len(t):
        fail(f"{len(frames)} frames in the collection, the run has {len(t)} snapshots")
    for k, (time, path) in enumerate(frames):
        if time != t[k]:
            fail(f"frame {k}: timestep {time} != {t[k]}")
        m = meshio.read(path)
        if len(m.points) != len(d):
            fail(f"frame {k}: {len(m.points)} points, expected {len(d)}")
        close(m.points, r[k], f"frame {k} points", 0.0)
        scalar = {name: np.ravel(m.point_data[name]) for name in ("radius", "diameter", "id")}
        close(scalar["radius"], 0.5 * d, f"frame {k} radius", 0.0)
        close(scalar["diameter"], d, f"frame {k} diameter", 0.0)
        close(m.point_data["velocity"], v[k], f"frame {k} velocity", 0.0)
        close(m.point_data["spin"], w[k], f"frame {k} spin", 0.0)
        if list(scalar["id"]) != list(range(len(d))):
            fail(f"frame {k}: ids are not 0 ... N-1")
        if np.ravel(m.field_data.get("TimeValue", [None])).tolist() != [t[k]]:
            fail(f"frame {k}: field data TimeValue {m.field_data.get('TimeValue')} != {t[k]}")
        if sum(len(c.data) for c in m.cells) != len(d):
            fail(f"frame {k}: not one vertex cell per particle")
    return f"{len(frames)} frames of {len(d)} particles"


def check_walls(out, snaps, expect_yb):
    try:
        import meshio
    except ImportError as e:
        skip("python3-meshio", e)
    t, d, r, v, w, attrs = snaps
    series = json.load(open(out))
    files = series["files"]
    if series.get("file-series-version") != "1.0" or len(files) != len(t):
        fail(f"{len(files)} files in the series, the run has {len(t)} snapshots")
    ri, ro, ytop = float(attrs["r_inner"]), float(attrs["r_outer"]), float(attrs["y_top"])
    for k, entry in enumerate(files):
        if entry["time"] != t[k]:
            fail(f"frame {k}: time {entry['time']} != {t[k]}")
        m = meshio.read(os.path.join(os.path.dirname(out), entry["name"]), file_format="vtk")
        if [c.type for c in m.cells] != ["triangle"]:
            fail(f"frame {k}: cells {[c.type for c in m.cells]}, not triangles only")
        pts = m.points
        polys = m.cells[0].data
        wall = np.ravel(m.cell_data["wall"][0])
        yb = expect_yb[k]
        for wid, name in enumerate(["top", "bottom", "inner", "outer"]):
            tri = polys[wall == wid]
            if len(tri) == 0:
                fail(f"frame {k}: no {name} wall")
            p = pts[np.unique(tri)]
            rho = np.hypot(p[:, 0], p[:, 2])
            if wid < 2:
                y = ytop if wid == 0 else yb
                close(p[:, 1], np.full(len(p), y), f"frame {k} {name} height", 1e-12)
                if not (abs(rho.min() - ri) < 1e-12 and abs(rho.max() - ro) < 1e-12):
                    fail(f"frame {k}: {name} spans rho {rho.min()} ... {rho.max()}, not {ri} ... {ro}")
                # its area: the annulus, inscribed polygons (within 0.1 %)
                a, b, c = (pts[tri[:, j]] for j in range(3))
                area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
                exact = math.pi * (ro * ro - ri * ri)
                if not abs(area - exact) < 1e-3 * exact:
                    fail(f"frame {k}: {name} area {area}, annulus {exact}")
            else:
                radius = ri if wid == 2 else ro
                close(rho, np.full(len(p), radius), f"frame {k} {name} radius", 1e-12)
                if not (abs(p[:, 1].min() - yb) < 1e-12 and abs(p[:, 1].max() - ytop) < 1e-12):
                    fail(f"frame {k}: {name} spans y {p[:, 1].min()} ... {p[:, 1].max()}, not {yb} ... {ytop}")
    return f"{len(files)} frames, bottom at {expect_yb[0]:.6g} ... {expect_yb[-1]:.6g}"


def main():
    mode, out, run = sys.argv[1], sys.argv[2], sys.argv[3]
    snaps = run_snapshots(run)
    if mode == "extxyz":
        msg = check_extxyz(out, snaps)
    elif mode == "lammps-ase":
        msg = check_lammps_ase(out, snaps)
    elif mode == "lammps-plain":
        msg = check_lammps_plain(out, snaps)
    elif mode == "vtu":
        msg = check_vtu(out, snaps)
    elif mode == "walls":
        msg = check_walls(out, snaps, [float(x) for x in sys.argv[4].split(",")])
    else:
        fail(f"unknown mode {mode}")
    print("ok", mode, msg)


if __name__ == "__main__":
    main()
