#!/usr/bin/python3
"""Table nosh: shearing regimes for different horizontal-wall properties (elastic side walls, no
glued particles, no oscillations; one of eps_w, beta0_w, mu_w varied on both horizontal walls).
Each run's steady velocity profile u(y) = v_theta/(Omega_top rho) is classified:
  no shearing          max u < 0.05 (the particles barely move);
  linear-asymmetric    a rising straight line fits u (R^2 >= 0.9) and the slip at the bottom
                       wall, u_bottom, exceeds the slip at the top wall, 1 - u_top;
  nonlinear            otherwise.
A bin without particle volume has no velocity (NaN) and is left out: the slips are those of the
lowest and the highest bin with particles; fewer than three such bins leave the regime undefined.
The figure shows the table of regimes and the profiles behind it (against y in <d>, the bin
number on the right)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, position_axis  # noqa: E402


def regime(u):
    u = np.asarray(u, float)
    y = np.arange(len(u))[np.isfinite(u)]
    u = u[np.isfinite(u)]
    if len(u) < 3:
        return "undefined"
    if u.max() < 0.05:
        return "no shearing"
    c = np.polyfit(y, u, 1)
    r2 = 1 - np.sum((u - np.polyval(c, y)) ** 2) / max(np.sum((u - u.mean()) ** 2), 1e-300)
    if r2 >= 0.9 and c[0] > 0 and u[0] > 1 - u[-1]:
        return "linear-asymmetric"
    return "nonlinear"


P = Plot("nosh")
groups = (("epsilon", r"$\epsilon_w$"), ("beta0", r"$\beta_{0w}$"), ("mu", r"$\mu_w$"))
profiles, rows = {}, []
for g, sym in groups:
    for e in P.entries(g):
        res = P.result(e.scene, "profiles")
        u = res["profiles/steady/y_vtheta_scaled"][()]
        edges = res["profiles/y_edges"][()]
        profiles[e.key] = (u, edges, regime(u))
        rows.append((sym, float(e.key.split("=")[1]), profiles[e.key][2], g))
# the table: one row per range of equal regime of a varied parameter, merged as in the paper
cells = []
for g, sym in groups:
    vals = sorted((v, r) for s, v, r, _ in rows if s == sym)
    start = 0
    for k in range(1, len(vals) + 1):
        if k == len(vals) or vals[k][1] != vals[start][1]:
            lo, hi = vals[start][0], vals[k - 1][0]
            cells.append((sym, f"{lo:g} – {hi:g}" if lo != hi else f"{lo:g}", vals[start][1], g))
            start = k

table_h = 0.24 * (len(cells) + 1) + 0.3
fig, ax = P.figure(2, 3, h=1.0, title=f"table nosh: shearing regimes ({P.R.scale} scale)",
                   gridspec_kw={"height_ratios": [table_h, 3.2]})
fig.set_size_inches(fig.get_size_inches()[0], table_h + 3.2 + 0.35)
gs = ax[0, 0].get_gridspec()
for a in ax[0]:
    a.remove()
tab = fig.add_subplot(gs[0, :])
tab.axis("off")
tab.set_title("shearing regimes for different horizontal-wall properties")
t = tab.table(cellText=[list(c[:3]) for c in cells], colLabels=["wall property", "values", "regime"],
              cellLoc="center", bbox=[0.15, 0.0, 0.7, 1.0])
t.auto_set_font_size(False)
t.set_fontsize(9)
P.data.put("table/columns", np.array([f"{g} {v}" for _, v, _, g in cells]), "")
P.data.put("table/regimes", np.array([r for _, _, r, _ in cells]), "")
for j, (g, sym) in enumerate(groups):
    a = ax[1, j]
    for i, e in enumerate(P.entries(g)):
        u, edges, r = profiles[e.key]
        a.plot(u, 0.5 * (edges[1:] + edges[:-1]), "^-", ms=3, color=COLORS[i % len(COLORS)],
               label=f"{e.legend}: {r}")
        P.data.put(f"{g}/{e.key}/y_vtheta_scaled", u, "1", regime=r)
    a.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$")
    a.set_xlim(min(0.0, a.dataLim.x0 * 1.05), 1.05)
    if j:
        a.sharey(ax[1, 0])
    position_axis(a, edges, "y", left=j == 0, right=j == len(groups) - 1)
    # below the panel: a legend inside would cover the profiles
    a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=1, frameon=False)
    a.set_title(f"varied {sym}", loc="left")
P.save(fig)
