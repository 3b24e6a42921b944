#!/usr/bin/python3
"""fsensors: stress sensor layouts on the bottom wall of the typical cell: (a) square sensors
d_s = 1.09 <d> wholly inside the annulus (124), (b) sector-shaped sensors (m equal sectors)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from matplotlib.patches import Circle, Rectangle, Wedge  # noqa: E402
from plotlib import Plot, letter  # noqa: E402

P = Plot("fsensors")
e = P.entries()[0]
run = P.run(e.scene)
ri, ro = run.header["r_inner"], run.header["r_outer"]
fig, ax = P.figure(1, 2, h=3.4, title=f"fsensors: sensor layouts ({P.R.scale} scale)")
for i, name in enumerate(("sensors-square", "sensors-sector")):
    s = P.result(e.scene, name)["sensors"]
    layout = str(s.attrs["layout"])
    a0, a1, b0, b1 = (s[k][()] for k in ("a0", "a1", "b0", "b1"))
    a = ax[0, i]
    for r in (ri, ro):
        a.add_patch(Circle((0, 0), r, fill=False, lw=1.2, color="k"))
    for k in range(len(a0)):
        if layout.startswith("square"):
            a.add_patch(Rectangle((a0[k], b0[k]), a1[k] - a0[k], b1[k] - b0[k], fill=True,
                                  fc="0.85", ec="k", lw=0.4))
        else:
            a.add_patch(Wedge((0, 0), b1[k], np.degrees(a0[k]), np.degrees(a1[k]), width=b1[k] - b0[k],
                              fc="0.85" if k % 2 else "0.65", ec="k", lw=0.4))
    a.set_xlim(-ro * 1.05, ro * 1.05)
    a.set_ylim(-ro * 1.05, ro * 1.05)
    a.set_aspect("equal")
    a.set_xlabel(r"x [$\langle d\rangle$]")
    a.set_ylabel(r"z [$\langle d\rangle$]")
    letter(a, i, f"{layout}: {len(a0)} sensors")
    for k, v in (("a0", a0), ("a1", a1), ("b0", b0), ("b1", b1)):
        P.data.put(f"{'ab'[i]}/{k}", v, "<d> or rad", layout=layout)
P.save(fig)
