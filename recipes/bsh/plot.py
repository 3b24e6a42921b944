#!/usr/bin/python3
"""bsh: effect of the oscillation amplitude (at f = 36.6 Hz) and frequency (at A = 1 <d>) on the
oscillating base system gb (d). (a), (c) velocity (filled triangles) and volume fraction (open
circles) profiles; (b), (d) equilibrating times (tangent method) vs A and f."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, profile_panel  # noqa: E402

P = Plot("bsh")
fig, ax = P.figure(1, 4, w=2.3, h=2.4, title=f"bsh: amplitude and frequency sweeps ({P.R.scale} scale)")
for j, (group, xs, xlabel) in enumerate((("A", "bottom.amplitude", r"A [$\langle d\rangle$]"),
                                         ("omega", "bottom.angular_frequency", "f [Hz]"))):
    a = ax[0, 2 * j]
    x, te = [], []
    for i, e in enumerate(P.entries(group)):
        profile_panel(P, a, e, transients=False, key=f"{'ac'[j]}/{e.key}",
                      style={"color": COLORS[i % len(COLORS)], "label": e.legend})
        at = P.result(e.scene, "energy")["energy"].attrs
        v = float(P.scene(e.scene).value(xs))
        x.append(v / (2 * np.pi) if group == "omega" else v)
        te.append(float(at["t_e"]) if str(at.get("tangent", "")) == "found" else np.nan)
    h, lab = a.get_legend_handles_labels()
    a.legend(h[1::2], lab[1::2], loc="lower right", fontsize=5.5)
    a.set_title(f"({'ac'[j]}) profiles", loc="left")
    b = ax[0, 2 * j + 1]
    b.plot(x, te, "o-", color="k", mfc="white")
    b.set_xlabel(xlabel)
    b.set_ylabel(r"$t_e$ [s]")
    b.set_ylim(bottom=0)
    b.set_title(f"({'bd'[j]}) equilibrating time", loc="left")
    P.data.put(f"{'bd'[j]}/x", np.array(x), "<d>" if group == "A" else "Hz")
    P.data.put(f"{'bd'[j]}/t_e", np.array(te), "s")
P.save(fig)
