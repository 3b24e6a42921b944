#!/usr/bin/python3
"""bsw: effect of the side-wall properties on the oscillating system without glued particles.
Top: profiles with transients against y in <d> (the bin number on the right); bottom: scaled
energy."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_legend, energy_panel, letter, profile_legend, profile_panel, share_rows  # noqa: E402

P = Plot("bsw")
runs = P.entries()
fig, ax = P.figure(2, 4, h=2.1, title=f"bsw: side walls ({P.R.scale} scale)")
share_rows(ax, (0,))
for i, e in enumerate(runs):
    profile_panel(P, ax[0, i], e, left=i == 0, right=i == len(runs) - 1)
    letter(ax[0, i], i, e.legend.replace(": ", "\n"))
    energy_panel(P, ax[1, i], e)
P.legend(fig, profile_legend(P, fig) + energy_legend(), ncol=3)
P.save(fig)
