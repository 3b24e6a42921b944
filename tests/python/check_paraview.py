"""ParaView's own Xdmf3 reader (Xdmf3ReaderS, under pvbatch) on `shearcell-analyze export --format
xdmf`, run by tests/test_particle_export.cpp:

  pvbatch check_paraview.py RUN.xdmf RUN.h5

Every snapshot of the run file is a time step of the reader, at its time, with N points at the
snapshot's positions (to the bit: the XDMF points into run.h5) and the point arrays diameter,
velocity and spin equal to the run file's d, v and w.
"""
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import Xdmf3ReaderS
from vtk.util.numpy_support import vtk_to_numpy

xdmf, run = sys.argv[1], sys.argv[2]
with h5py.File(run, "r") as f:
    times = f["snapshots/t"][()]
    r, v, w, d = f["snapshots/r"][()], f["snapshots/v"][()], f["snapshots/w"][()], f["snapshots/d"][()]
reader = Xdmf3ReaderS(FileName=[xdmf])
reader.UpdatePipelineInformation()
steps = list(reader.TimestepValues)
assert len(times) >= 2 and steps == list(times), (steps, list(times))
for k, t in enumerate(steps):
    reader.UpdatePipeline(t)
    grid = servermanager.Fetch(reader)
    assert grid.GetNumberOfPoints() == len(d), (k, grid.GetNumberOfPoints(), len(d))
    points = vtk_to_numpy(grid.GetPoints().GetData())
    assert np.array_equal(points, r[k]), f"frame {k}: points are not snapshot {k}'s positions"
    data = grid.GetPointData()
    for name, want in (("diameter", d), ("velocity", v[k]), ("spin", w[k])):
        got = vtk_to_numpy(data.GetArray(name))
        assert np.array_equal(got, want), f"frame {k}: {name} differs from the run file"
print(f"paraview: {len(steps)} frames of {len(d)} points read by Xdmf3ReaderS; ok")
