#!/usr/bin/python3
"""cp_bw: position of the stress-controlled bottom wall h = y_b (in <d>; 0 is its rest position,
a distance H = 10.54 <d> from the top wall) vs time for several shear rates V (/controller, or
/series yb when the controller log is empty)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, COLUMN_WIDTH, Plot, note  # noqa: E402

P = Plot("cp_bw")
fig, ax = P.figure(1, 1, h=3.2, width=COLUMN_WIDTH,
                   title=f"cp_bw: bottom-wall position\nunder constant pressure ({P.R.scale} scale)")
a = ax[0, 0]
empty = []
for i, e in enumerate(P.entries()):
    run = P.run(e.scene)
    src = "controller" if run.lengths["controller"] > 0 else "series"
    if src == "series":
        empty.append(e.legend)
    t, yb = run.table(src, ["t", "yb"]).values()
    a.plot(t, yb, lw=0.9, color=COLORS[i % len(COLORS)], label=e.legend)
    P.data.put(f"{e.key}/t", t, "s", source=src)
    P.data.put(f"{e.key}/yb", yb, "<d>", source=src)
if empty:
    note(a, "no controller log (the wall did\nnot move) for " + ", ".join(empty), loc=(0.03, 0.03), va="bottom")
a.set_xlabel("t [s]")
a.set_ylabel(r"h = $y_b$ [$\langle d\rangle$]")
# below the panel: the runs' lines fill it
P.legend(fig, a.get_legend_handles_labels()[0], ncol=2)
P.save(fig)
