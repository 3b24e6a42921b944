#!/usr/bin/python3
"""bsw: effect of the side-wall properties on the oscillating system without glued particles.
Top: profiles with transients; bottom: scaled energy."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_panel, letter, profile_panel  # noqa: E402

P = Plot("bsw")
fig, ax = P.figure(2, 4, title=f"bsw: side walls ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    profile_panel(P, ax[0, i], e)
    letter(ax[0, i], i, e.legend)
    energy_panel(P, ax[1, i], e)
ax[0, 0].legend(loc="lower right")
P.save(fig)
