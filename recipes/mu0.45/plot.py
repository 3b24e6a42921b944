#!/usr/bin/python3
"""mu0.45: scaled energies in the transition interval for (a) mu_w = 0.45 at several V, (b)
mu_w(top) = 0.45 and several mu_w(bottom), V = 10 rad/s. Tangent-method t_c marked."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, energy_panel  # noqa: E402

P = Plot("mu0.45")
fig, ax = P.figure(1, 2, w=3.0, h=2.4, title=f"mu0.45: delayed dynamics at μ_w = 0.45 ({P.R.scale} scale)")
for j, (group, title) in enumerate((("V", r"(a) $\mu_w$ = 0.45, varied V"),
                                    ("mu_bottom", r"(b) $\mu_w$(top) = 0.45, V = 10 rad/s"))):
    for i, e in enumerate(P.entries(group)):
        a = energy_panel(P, ax[0, j], e, key=f"{'ab'[j]}/{e.key}", label=e.legend, color=COLORS[i],
                         tangent=True, steady=False)
    ax[0, j].legend(loc="upper left")
    ax[0, j].set_title(title, loc="left")
P.save(fig)
