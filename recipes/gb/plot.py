#!/usr/bin/python3
"""gb: typical cell, four boundary conditions. Rows: velocity and volume fraction profiles (steady,
with the transient shadow) against y in <d> (the bin number on the right), scaled energy (insets:
its last 5 wall periods in the oscillating runs), mean diameter per y bin (a gap where a bin holds
no centre)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import (Plot, diameter_panel, energy_legend, energy_panel,  # noqa: E402
                     letter, profile_legend, profile_panel, share_rows)

P = Plot("gb")
fig, ax = P.figure(3, 4, h=2.0, title=f"gb: typical configurations ({P.R.scale} scale)")
share_rows(ax, (0, 2))
runs = P.entries()
for i, e in enumerate(runs):
    edge = {"left": i == 0, "right": i == len(runs) - 1}
    profile_panel(P, ax[0, i], e, **edge)
    letter(ax[0, i], i, e.legend.replace(", ", ",\n"))
    energy_panel(P, ax[1, i], e, inset=e.key in "cd")
    diameter_panel(P, ax[2, i], e, **edge)
    # nu counting centres (not drawn: the data for validate.py's gb-numax under both conventions)
    centre = P.result(e.scene, "profiles-centre")["profiles/steady/y_nu"][()]
    P.data.put(f"{e.key}/profiles_centre/y_nu", centre, "1", binning="centre")
P.legend(fig, profile_legend(P, fig) + energy_legend(), ncol=3)
P.save(fig)
