#!/usr/bin/python3
"""wide_01: wide cell (N = 5000, R_i = 5, R_o = 15), four boundary conditions. Rows: y profiles of
v_theta/(Omega rho) and nu (with transients); the y profiles of v_theta/(Omega rho) inside the
cylindrical shells 2 to 5 of five (scaled by each shell's shearing velocity Omega rho; re-binned
from snapshots, the steady range's joint (y bin, shell) profiles), with the whole volume's as a
solid line (shell 1, by the inner wall, is dilute and not shown, as in the paper); radial volume
fraction profiles; scaled energy."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import numpy as np  # noqa: E402

from plotlib import COLORS, Plot, energy_panel, letter, profile_panel  # noqa: E402


def shells_panel(P, a, e):
    res = P.result(e.scene, "profiles-shells")
    st = res["profiles/steady"]
    joint = st["yr_vtheta_scaled"][()]  # [y bin, shell]
    n = np.arange(1, joint.shape[0] + 1)
    for k in range(1, joint.shape[1]):
        a.plot(joint[:, k], n, marker="^v<>"[k - 1], ms=3, ls="--", lw=0.8, color=COLORS[k - 1],
               label=f"shell {k + 1}")
        P.data.put(f"{e.key}/shells/shell{k + 1}_vtheta_scaled", joint[:, k], "1")
    whole = st["y_vtheta_scaled"][()]
    a.plot(whole, n, "k-", lw=1.2, label="whole volume")
    P.data.put(f"{e.key}/shells/whole_vtheta_scaled", whole, "1")
    P.data.put(f"{e.key}/shells/y_bin", n, "count")
    a.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$ in shells")
    a.set_ylabel("y bin number")
    a.set_xlim(left=0)
    a.legend(loc="lower right", fontsize=5.5)


P = Plot("wide_01")
fig, ax = P.figure(4, 4, title=f"wide_01: wide configurations ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    profile_panel(P, ax[0, i], e)
    letter(ax[0, i], i, e.legend)
    shells_panel(P, ax[1, i], e)
    profile_panel(P, ax[2, i], e, field="r", velocity=False, key=f"{e.key}/r_density")
    ax[2, i].set_ylabel("r shell number")
    energy_panel(P, ax[3, i], e)
ax[0, 0].legend(loc="lower right")
P.save(fig)
