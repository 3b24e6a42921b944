#!/usr/bin/python3
"""bnosh1: linear-asymmetric profiles with elastic, smooth side walls (no glued particles, no
oscillations) at several shear rates V. Top: profiles with transients against y in <d> (the bin
number on the right); bottom: scaled energy."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_legend, energy_panel, letter, profile_legend, profile_panel, share_rows  # noqa: E402

P = Plot("bnosh1")
runs = P.entries()
fig, ax = P.figure(2, len(runs), h=2.0, title=f"bnosh1: elastic side walls, shear-rate sweep ({P.R.scale} scale)")
share_rows(ax, (0,))
for i, e in enumerate(runs):
    profile_panel(P, ax[0, i], e, left=i == 0, right=i == len(runs) - 1)
    letter(ax[0, i], i, e.legend)
    energy_panel(P, ax[1, i], e)
P.legend(fig, profile_legend(P, fig) + energy_legend(), ncol=3)
P.save(fig)
