#!/usr/bin/python3
"""rms1: widths of the bottom-wall normal stress distributions of gb (a) vs the sector sensor
area A_s for several averaging times dt (in wall periods T_w): (a) width (eq. a_width) with the
slopes -0.5 and -0.21; (b) <sigma~>_nz; (c) collapse of the widths against dt A_s with the slopes
-0.5 and -0.3 and the log-bin means; (d) mean number of contacts per sensor per window. The
legend below names each dt's colour and the lines."""
import os
import sys

import numpy as np
from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, slope_guide  # noqa: E402

P = Plot("rms1")
e = P.entries()[0]
Tw = P.run(e.scene).wall_period
g = P.result(e.scene, "widths-bottom")["widths"]
dt, area = g["dt"][()], g["area"][()]
cols = {k: g[k][()] for k in ("width", "mean_nz", "mean_contacts")}
fig, ax = P.figure(2, 2, h=2.7, title=f"rms1: widths vs sensor area and averaging time ({P.R.scale} scale)")
panels = ((ax[0, 0], "width", r"width of $P(\tilde\sigma_n)$", "(a) width"),
          (ax[0, 1], "mean_nz", r"$\langle\tilde\sigma_n\rangle_{nz}$", "(b) mean of the non-zero stresses"),
          (ax[1, 1], "mean_contacts", "contacts per sensor and window", "(d) contacts"))
handles = []
for k, d in enumerate(np.unique(dt)):
    m = dt == d
    c = COLORS[k % len(COLORS)]
    label = rf"$\Delta t$ = {d / Tw:.2g} $T_w$"
    for a, col, ylabel, tag in panels:
        a.loglog(area[m], cols[col][m], "o-", ms=2.5, lw=0.8, color=c, mfc="white")
    ax[1, 0].loglog(d / Tw * area[m], cols["width"][m], "o", ms=2.5, color=c, mfc="white")
    handles.append(Line2D([], [], marker="o", ms=2.5, lw=0.8, color=c, mfc="white", label=label))
    for col in cols:
        P.data.put(f"dt{k}/{col}", cols[col][m], "1" if col != "mean_contacts" else "count", dt=float(d),
                   dt_Tw=float(d / Tw))
    P.data.put(f"dt{k}/area", area[m], "<d>^2", dt=float(d), dt_Tw=float(d / Tw))
for a, col, ylabel, tag in panels:
    a.set_xlabel(r"$A_s$ [$\langle d\rangle^2$]")
    a.set_ylabel(ylabel)
    a.set_title(tag, loc="left")
w = cols["width"]
ok = np.isfinite(w) & (w > 0)
if ok.any():
    # guides inside the data's range, labelled on their inner side (below the upper one, above
    # the lower one)
    a0 = area[ok].min()
    slope_guide(ax[0, 0], a0, a0 * 10, w[ok].max() * 1.15, -0.5, side="above")
    slope_guide(ax[0, 0], area[ok].max() / 10, area[ok].max(), w[ok].min() / 1.15, -0.21, side="below")
x = dt / Tw * area
c = P.result(e.scene, "widths-bottom")["collapse"]
bx, bw = c["bin_x"][()] / Tw, c["bin_width"][()]
ax[1, 0].loglog(bx, bw, "-", color="0.3", lw=1.6)
P.data.put("collapse/x", c["x"][()] / Tw, "T_w <d>^2", wall_period=float(Tw))
P.data.put("collapse/width", c["width"][()], "1")
P.data.put("collapse/bin_x", bx, "T_w <d>^2", wall_period=float(Tw))
P.data.put("collapse/bin_width", bw, "1")
if ok.any():
    slope_guide(ax[1, 0], x[ok].min(), x[ok].min() * 10, w[ok].max() * 1.15, -0.5, side="above")
    slope_guide(ax[1, 0], x[ok].max() / 10, x[ok].max(), w[ok].min() / 1.15, -0.3, side="below")
ax[1, 0].set_xlabel(r"$\Delta t\,A_s$ [$T_w\,\langle d\rangle^2$]")
ax[1, 0].set_ylabel(r"width of $P(\tilde\sigma_n)$")
ax[1, 0].set_title(r"(c) collapse against $\Delta t\,A_s$", loc="left")
for a in (ax[0, 0], ax[1, 0]):
    a.margins(y=0.12)  # room for the slope labels
handles += [Line2D([], [], color="0.3", lw=1.6, label="log-bin means (c)"),
            Line2D([], [], color="k", lw=0.7, label="slope guides")]
P.legend(fig, handles, ncol=4)
P.save(fig)
