#!/usr/bin/python3
"""bnosh1: linear-asymmetric profiles with elastic, smooth side walls (no glued particles, no
oscillations) at several shear rates V. Top: profiles with transients; bottom: scaled energy."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_panel, letter, profile_panel  # noqa: E402

P = Plot("bnosh1")
runs = P.entries()
fig, ax = P.figure(2, len(runs), title=f"bnosh1: elastic side walls, shear-rate sweep ({P.R.scale} scale)")
for i, e in enumerate(runs):
    profile_panel(P, ax[0, i], e)
    letter(ax[0, i], i, e.legend)
    energy_panel(P, ax[1, i], e)
ax[0, 0].legend(loc="lower right")
P.save(fig)
