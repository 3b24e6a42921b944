#!/usr/bin/python3
"""bnosh5: the transition interval of the delayed-dynamics runs: scaled energy with the tangent
at the maximum slope; its crossing with 0 gives t_c, with the steady level t_e. Two panels a row;
the legend below names each line."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, energy_legend, energy_panel, letter, note  # noqa: E402

P = Plot("bnosh5")
runs = P.entries()
cols = min(2, len(runs))
rows = -(-len(runs) // cols)
fig, ax = P.figure(rows, cols, h=2.4, title=f"bnosh5: $t_c$ and $t_e$ by the tangent method ({P.R.scale} scale)")
for i, e in enumerate(runs):
    a = ax[i // cols, i % cols]
    at = energy_panel(P, a, e, tangent=True)
    letter(a, i, e.legend)
    if str(at.get("tangent", "")) == "found":
        note(a, f"$t_c$ = {at['t_c']:.3g} s\n$t_e$ = {at['t_e']:.3g} s\n"
             rf"$\delta t_e$ = {at['t_e'] - at['t_c']:.3g} s", loc=(0.97, 0.05), ha="right", va="bottom")
    else:
        note(a, "energy never rises: no $t_c$", loc=(0.97, 0.95), ha="right")
for a in ax.flat[len(runs):]:
    a.remove()
P.legend(fig, energy_legend(tangent=True), ncol=3)
P.save(fig)
