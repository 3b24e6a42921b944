#!/usr/bin/python3
"""mu0.45: scaled energies in the transition interval for (a) mu_w = 0.45 at several V, (b)
mu_w(top) = 0.45 and several mu_w(bottom), V = 10 rad/s (one colour per run, named in each
panel's legend); smoothed, with the tangent at the maximum slope and t_c, t_e marked (the
legend below names the line styles)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, energy_legend, energy_panel  # noqa: E402

P = Plot("mu0.45")
fig, ax = P.figure(1, 2, h=3.0, title=f"mu0.45: delayed dynamics at $\\mu_w$ = 0.45 ({P.R.scale} scale)")
for j, (group, title) in enumerate((("V", r"(a) $\mu_w$ = 0.45, varied V"),
                                    ("mu_bottom", "(b) $\\mu_w$(top) = 0.45,\nV = 10 rad/s"))):
    for i, e in enumerate(P.entries(group)):
        energy_panel(P, ax[0, j], e, key=f"{'ab'[j]}/{e.key}", label=e.legend, color=COLORS[i],
                     tangent=True, steady=False)
    ax[0, j].legend(loc="best")
    ax[0, j].set_title(title, loc="left")
P.legend(fig, energy_legend(steady=False, tangent=True), ncol=2)
P.save(fig)
