#!/usr/bin/python3
"""rms1: widths of the bottom-wall normal stress distributions of gb (a) vs the sector sensor
area A_s for several averaging times dt: (a) width (eq. a_width) with the slopes -0.5 and -0.21;
(b) <sigma~>_nz; (c) collapse of the widths against dt A_s with the slopes -0.5 and -0.3;
(d) mean number of contacts per sensor per window."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, slope_guide  # noqa: E402

P = Plot("rms1")
e = P.entries()[0]
g = P.result(e.scene, "widths-bottom")["widths"]
dt, area = g["dt"][()], g["area"][()]
cols = {k: g[k][()] for k in ("width", "mean_nz", "mean_contacts")}
fig, ax = P.figure(2, 2, w=3.0, h=2.4, title=f"rms1: widths vs sensor area and averaging time ({P.R.scale} scale)")
panels = ((ax[0, 0], "width", "width", "(a)"), (ax[0, 1], "mean_nz", r"$\langle\tilde\sigma\rangle_{nz}$", "(b)"),
          (ax[1, 1], "mean_contacts", "contacts per sensor", "(d)"))
for k, d in enumerate(np.unique(dt)):
    m = dt == d
    for a, col, ylabel, tag in panels:
        a.loglog(area[m], cols[col][m], "o-", ms=2.5, lw=0.8, color=COLORS[k % len(COLORS)],
                 mfc="white", label=f"dt = {d:.4g} s")
    ax[1, 0].loglog(d * area[m], cols["width"][m], "o", ms=2.5, color=COLORS[k % len(COLORS)], mfc="white")
    for col in cols:
        P.data.put(f"dt{k}/{col}", cols[col][m], "1" if col != "mean_contacts" else "count", dt=float(d))
    P.data.put(f"dt{k}/area", area[m], "<d>^2", dt=float(d))
for a, col, ylabel, tag in panels:
    a.set_xlabel(r"$A_s$ [$\langle d\rangle^2$]")
    a.set_ylabel(ylabel)
    a.set_title(tag, loc="left")
ax[0, 0].legend(loc="lower left", fontsize=5)
w = cols["width"]
ok = np.isfinite(w) & (w > 0)
if ok.any():
    slope_guide(ax[0, 0], area.min(), area.min() * 10, w[ok].max(), -0.5)
    slope_guide(ax[0, 0], 10, 100, w[ok].min() * 1.5, -0.21)
x = dt * area
c = P.result(e.scene, "widths-bottom")["collapse"]
bx, bw = c["bin_x"][()], c["bin_width"][()]
ax[1, 0].loglog(bx, bw, "k-", lw=1, label="log-bin means")
P.data.put("collapse/x", c["x"][()], "s <d>^2")
P.data.put("collapse/width", c["width"][()], "1")
P.data.put("collapse/bin_x", bx, "s <d>^2")
P.data.put("collapse/bin_width", bw, "1")
if ok.any():
    slope_guide(ax[1, 0], x[ok].min(), x[ok].min() * 10, w[ok].max(), -0.5)
    slope_guide(ax[1, 0], x[ok].max() / 10, x[ok].max(), w[ok].min() * 2, -0.3)
ax[1, 0].set_xlabel(r"$\Delta t\,A_s$ [s $\langle d\rangle^2$]")
ax[1, 0].set_ylabel("width")
ax[1, 0].set_title("(c) collapse", loc="left")
ax[1, 0].legend(loc="lower left", fontsize=5)
P.save(fig)
