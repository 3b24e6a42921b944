#!/usr/bin/python3
"""gb_conf: the glued particles on the shearing surface seen from above (x, z plane), (a) the
typical cell with 100, (b) the wide cell with 250 (surface fraction about 30 %)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from matplotlib.patches import Circle  # noqa: E402
from plotlib import Plot, letter  # noqa: E402

P = Plot("gb_conf")
fig, ax = P.figure(1, 2, h=3.4, title=f"gb_conf: glued particles on the top wall ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    run = P.run(e.scene)
    ri, ro = run.header["r_inner"], run.header["r_outer"]
    g = run.glued()
    x, z, d = g["x"], g["z"], g["d"]
    a = ax[0, i]
    for r in (ri, ro):
        a.add_patch(Circle((0, 0), r, fill=False, lw=1, color="k"))
    for xi, zi, di in zip(x, z, d):
        a.add_patch(Circle((xi, zi), di / 2, color="0.3", lw=0))
    frac = np.sum(np.pi * d ** 2 / 4) / (np.pi * (ro ** 2 - ri ** 2))
    a.set_xlim(-ro * 1.05, ro * 1.05)
    a.set_ylim(-ro * 1.05, ro * 1.05)
    a.set_aspect("equal")
    a.set_xlabel(r"x [$\langle d\rangle$]")
    a.set_ylabel(r"z [$\langle d\rangle$]")
    letter(a, i, f"{e.legend}: {frac:.0%} of the area")
    for k, v in (("x", x), ("z", z), ("d", d)):
        P.data.put(f"{e.key}/{k}", v, "<d>")
    P.data.put(f"{e.key}/area_fraction", frac, "1")
P.save(fig)
