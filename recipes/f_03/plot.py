#!/usr/bin/python3
"""f_03: constant-pressure run (glued particles, no oscillations), square sensors d_s = 1.09,
dt = T_w/10: normal stress PDFs on (a) the top and (b) the bottom wall with the least-squares
n-fit, tangential PDFs on (c) the top and (d) the bottom wall. The legend below names each line."""
import os
import sys

from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import STRESS_UNIT, Plot, letter, pdf_panel  # noqa: E402

P = Plot("f_03")
e = P.entries()[0]
fig, ax = P.figure(2, 2, h=2.5, title=f"f_03: constant-pressure stress PDFs, $\\langle\\sigma\\rangle$ in "
                   f"{STRESS_UNIT} ({P.R.scale} scale)")
for i, (wall, comp) in enumerate((("top", "normal"), ("bottom", "normal"), ("top", "tangential"),
                                  ("bottom", "tangential"))):
    a = ax[i // 2, i % 2]
    res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
    mean = pdf_panel(P, a, res, f"{'abcd'[i]}", component=comp, fit="lsq", annotate="mean",
                     marker="o" if comp == "normal" else "^")
    if comp != "normal":
        a.text(0.97, 0.97, rf"$\langle\sigma_t\rangle$ = {mean:.3g}", transform=a.transAxes, ha="right", va="top")
    letter(a, i, f"{wall} wall, {comp}")
P.legend(fig, [Line2D([], [], ls="", marker="o", ms=3, color="k", label="normal"),
               Line2D([], [], ls="-", lw=1, color="k", label="least-squares n-fit"),
               Line2D([], [], ls="", marker="^", ms=3, color="k", label="tangential")])
P.save(fig)
