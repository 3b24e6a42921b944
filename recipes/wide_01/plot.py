#!/usr/bin/python3
"""wide_01: wide cell (N = 5000, R_i = 5, R_o = 15), four boundary conditions. Rows: y profiles of
v_theta/(Omega rho) and nu (with transients); the velocity per cylindrical shell scaled by the
shell's shearing velocity, v_theta/(Omega rho) vs shell number (the run file's online profiles are
per y bin and per shell, not per (y, shell) pair, so the paper's y profile inside each shell is
shown as this radial profile instead); radial volume fraction profiles; scaled energy."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_panel, letter, profile_panel  # noqa: E402

P = Plot("wide_01")
fig, ax = P.figure(4, 4, title=f"wide_01: wide configurations ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    profile_panel(P, ax[0, i], e)
    letter(ax[0, i], i, e.legend)
    profile_panel(P, ax[1, i], e, field="r", density=False, key=f"{e.key}/r_velocity")
    ax[1, i].set_ylabel("r shell number")
    profile_panel(P, ax[2, i], e, field="r", velocity=False, key=f"{e.key}/r_density")
    ax[2, i].set_ylabel("r shell number")
    energy_panel(P, ax[3, i], e)
ax[0, 0].legend(loc="lower right")
P.save(fig)
