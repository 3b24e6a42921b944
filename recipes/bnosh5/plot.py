#!/usr/bin/python3
"""bnosh5: the transition interval of the delayed-dynamics runs: scaled energy with the tangent
at the maximum slope; its crossing with 0 gives t_c, with the steady level t_e."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_panel, letter, note  # noqa: E402

P = Plot("bnosh5")
runs = P.entries()
fig, ax = P.figure(1, len(runs), title=f"bnosh5: t_c and t_e by the tangent method ({P.R.scale} scale)")
for i, e in enumerate(runs):
    a = energy_panel(P, ax[0, i], e, tangent=True)
    letter(ax[0, i], i, e.legend)
    if str(a.get("tangent", "")) == "found":
        note(ax[0, i], f"$t_c$ = {a['t_c']:.3g} s\n$t_e$ = {a['t_e']:.3g} s\n"
             rf"$\delta t_e$ = {a['t_e'] - a['t_c']:.3g} s", loc=(0.55, 0.3))
    else:
        note(ax[0, i], "energy never rises: no t_c", loc=(0.4, 0.3))
P.save(fig)
