#!/usr/bin/python3
"""bsh: effect of the oscillation amplitude (at f = 36.6 Hz) and frequency (at A = 1 <d>) on the
oscillating base system gb (d). (a), (c) velocity (filled triangles) and volume fraction (open
circles) profiles against y in <d> (the bin number on the right), one colour per run; (b), (d)
equilibrating times (tangent method) vs A and f, each run's point in its colour (named there)."""
import os
import sys

import numpy as np
from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, note, profile_panel  # noqa: E402

P = Plot("bsh")
fig, ax = P.figure(2, 2, h=2.8, title=f"bsh: amplitude and frequency sweeps ({P.R.scale} scale)")
for j, (group, xs, xlabel) in enumerate((("A", "bottom.amplitude", r"A [$\langle d\rangle$]"),
                                         ("omega", "bottom.angular_frequency", "f [Hz]"))):
    a = ax[j, 0]
    x, te, handles = [], [], []
    for i, e in enumerate(P.entries(group)):
        c = COLORS[i % len(COLORS)]
        profile_panel(P, a, e, transients=False, key=f"{'ac'[j]}/{e.key}", style={"color": c, "label": e.legend})
        handles.append(Line2D([], [], color=c, lw=1, marker="o", label=e.legend))
        at = P.result(e.scene, "energy")["energy"].attrs
        v = float(P.scene(e.scene).value(xs))
        x.append(v / (2 * np.pi) if group == "omega" else v)
        te.append(float(at["t_e"]) if str(at.get("tangent", "")) == "found" else np.nan)
    a.set_title(f"({'ac'[j]}) profiles", loc="left")
    b = ax[j, 1]
    b.plot(x, te, "-", color="0.5", lw=0.8)
    for i, (xi, ti) in enumerate(zip(x, te)):
        b.plot([xi], [ti], "o", color=COLORS[i % len(COLORS)], ms=5)
    pad = 0.1 * (max(x) - min(x)) if max(x) > min(x) else 0.5
    b.set_xlim(min(x) - pad, max(x) + pad)
    b.set_xlabel(xlabel)
    b.set_ylabel(r"$t_e$ [s]")
    b.set_ylim(bottom=0)
    b.set_title(f"({'bd'[j]}) equilibrating time", loc="left")
    b.legend(handles=handles, loc="best")
    if not np.isfinite(te).any():
        note(b, "no run with a rise of the\nenergy to its level: no $t_e$", loc=(0.03, 0.05), va="bottom")
    P.data.put(f"{'bd'[j]}/x", np.array(x), "<d>" if group == "A" else "Hz")
    P.data.put(f"{'bd'[j]}/t_e", np.array(te), "s")
P.legend(fig, [Line2D([], [], marker="^", ls="-", color="k", lw=1, label=r"$v_\theta/(\Omega_{top}\rho)$"),
               Line2D([], [], marker="o", ls="--", color="k", mfc="white", lw=1, label=r"$\nu$")])
P.save(fig)
