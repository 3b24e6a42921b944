#!/usr/bin/python3
"""gb: typical cell, four boundary conditions. Rows: velocity and volume fraction profiles (steady,
with the transient shadow), scaled energy (insets: kinetic energy over the last periods of the
oscillating runs), mean diameter per y bin."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, diameter_panel, energy_panel, letter, profile_panel  # noqa: E402

P = Plot("gb")
fig, ax = P.figure(3, 4, title=f"gb: typical configurations ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    profile_panel(P, ax[0, i], e)
    letter(ax[0, i], i, e.legend)
    energy_panel(P, ax[1, i], e, inset=e.key in "cd")
    diameter_panel(P, ax[2, i], e)
ax[0, 0].legend(loc="lower right")
P.save(fig)
