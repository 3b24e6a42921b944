#!/usr/bin/python3
"""Table nosh: shearing regimes for different horizontal-wall properties (elastic side walls, no
glued particles, no oscillations; one of eps_w, beta0_w, mu_w varied on both horizontal walls).
Each run's steady velocity profile u(y) = v_theta/(Omega_top rho) is classified:
  no shearing          max u < 0.05 (the particles barely move);
  linear-asymmetric    a rising straight line fits u (R^2 >= 0.9) and the slip at the bottom
                       wall, u_bottom, exceeds the slip at the top wall, 1 - u_top;
  nonlinear            otherwise.
The figure shows the table of regimes and the profiles behind it."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot  # noqa: E402


def regime(u):
    u = np.asarray(u, float)
    if not np.all(np.isfinite(u)) or np.nanmax(u) < 0.05:
        return "no shearing"
    y = np.arange(len(u))
    c = np.polyfit(y, u, 1)
    r2 = 1 - np.sum((u - np.polyval(c, y)) ** 2) / max(np.sum((u - u.mean()) ** 2), 1e-300)
    if r2 >= 0.9 and c[0] > 0 and u[0] > 1 - u[-1]:
        return "linear-asymmetric"
    return "nonlinear"


P = Plot("nosh")
groups = (("epsilon", r"$\epsilon_w$"), ("beta0", r"$\beta_{0w}$"), ("mu", r"$\mu_w$"))
fig, ax = P.figure(2, 3, w=2.6, h=2.2, title=f"table nosh: shearing regimes ({P.R.scale} scale)")
rows = []
for j, (g, sym) in enumerate(groups):
    a = ax[1, j]
    for i, e in enumerate(P.entries(g)):
        u = P.result(e.scene, "profiles")["profiles/steady/y_vtheta_scaled"][()]
        r = regime(u)
        value = float(e.key.split("=")[1])
        rows.append((sym, value, r))
        a.plot(u, np.arange(1, len(u) + 1), "^-", ms=3, color=COLORS[i % len(COLORS)],
               label=f"{e.legend}: {r}")
        P.data.put(f"{g}/{e.key}/y_vtheta_scaled", u, "1", regime=r)
    a.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$")
    a.set_ylabel("y bin number")
    a.set_xlim(0, 1.05)
    a.legend(loc="upper left", fontsize=5.5)
    a.set_title(f"varied {sym}", loc="left")
for a in ax[0]:
    a.remove()
tab = fig.add_subplot(2, 1, 1)
tab.axis("off")
tab.set_title("shearing regimes for different horizontal-wall properties", fontsize=8)
# the table: one column per varied parameter, ranges of equal regime merged as in the paper
cells, cols = [], []
for g, sym in groups:
    vals = [(v, r) for s, v, r in rows if s == sym]
    vals.sort()
    spans, start = [], 0
    for k in range(1, len(vals) + 1):
        if k == len(vals) or vals[k][1] != vals[start][1]:
            lo, hi = vals[start][0], vals[k - 1][0]
            spans.append((f"{sym} [{lo:g}-{hi:g}]" if lo != hi else f"{sym} = {lo:g}", vals[start][1]))
            start = k
    for head, r in spans:
        cols.append(head)
        cells.append(r)
P.data.put("table/columns", np.array(cols), "")
P.data.put("table/regimes", np.array(cells), "")
t = tab.table(cellText=[cells], colLabels=cols, cellLoc="center", bbox=[0.0, 0.25, 1.0, 0.5])
t.auto_set_font_size(False)
t.set_fontsize(6.5)
P.save(fig)
