#!/usr/bin/python3
"""wide_01: wide cell (N = 5000, R_i = 5, R_o = 15), four boundary conditions. Rows: y profiles of
v_theta/(Omega rho) and nu (with transients) against y in <d> (the bin number on the right); the y
profiles of v_theta/(Omega rho) inside the cylindrical shells 2 to 5 of five (scaled by each
shell's shearing velocity Omega rho; re-binned from snapshots, the steady range's joint (y bin,
shell) profiles), with the whole volume's as a solid line (shell 1, by the inner wall, is dilute
and not shown, as in the paper); radial volume fraction profiles against r in <d> (the shell
number on the right); scaled energy. One legend below names every line."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from plotlib import (COLORS, Plot, energy_legend, energy_panel, letter, position_axis, profile_legend,  # noqa: E402
                     profile_panel, share_rows)

SHELL_MARKERS = "^v<>"


def shells_panel(P, a, e, left, right):
    res = P.result(e.scene, "profiles-shells")
    st = res["profiles/steady"]
    edges = res["profiles/y_edges"][()]
    y = 0.5 * (edges[1:] + edges[:-1])
    joint = st["yr_vtheta_scaled"][()]  # [y bin, shell]
    for k in range(1, joint.shape[1]):
        a.plot(joint[:, k], y, marker=SHELL_MARKERS[k - 1], ms=3, ls="--", lw=0.8, color=COLORS[k - 1])
        P.data.put(f"{e.key}/shells/shell{k + 1}_vtheta_scaled", joint[:, k], "1")
    whole = st["y_vtheta_scaled"][()]
    a.plot(whole, y, "k-", lw=2.0)
    P.data.put(f"{e.key}/shells/whole_vtheta_scaled", whole, "1")
    P.data.put(f"{e.key}/shells/y_bin", np.arange(1, len(y) + 1), "count")
    P.data.put(f"{e.key}/shells/y_centre", y, "<d>")
    a.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$ in shells")
    a.set_xlim(left=min(0.0, float(np.nanmin(np.append(joint[:, 1:].ravel(), 0.0)))) * 1.05)
    position_axis(a, edges, "y", left, right)
    return joint.shape[1]


P = Plot("wide_01")
fig, ax = P.figure(4, 4, h=1.95, title=f"wide_01: wide configurations ({P.R.scale} scale)")
share_rows(ax, (0, 1, 2))
runs = P.entries()
shells = 0
for i, e in enumerate(runs):
    edge = {"left": i == 0, "right": i == len(runs) - 1}
    profile_panel(P, ax[0, i], e, **edge)
    letter(ax[0, i], i, e.legend.replace(", ", ",\n"))
    shells = shells_panel(P, ax[1, i], e, **edge)
    profile_panel(P, ax[2, i], e, field="r", velocity=False, key=f"{e.key}/r_density", **edge)
    energy_panel(P, ax[3, i], e)
handles = profile_legend(P, fig)
handles += [Line2D([], [], marker=SHELL_MARKERS[k - 1], ls="--", lw=0.8, color=COLORS[k - 1], label=f"shell {k + 1}")
            for k in range(1, shells)]
handles.append(Line2D([], [], color="k", lw=2.0, label="whole volume"))
P.legend(fig, handles + energy_legend(), ncol=4)
P.save(fig)
