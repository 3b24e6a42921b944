#!/usr/bin/python3
"""bnosh3: equilibrating time t_e (tangent method on the scaled energy) vs shear rate V, elastic
side walls, with the fit t_e = a/V (and the power law when >= 3 points)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, fit_failed, note, sweep_ticks  # noqa: E402

P = Plot("bnosh3")
fig, ax = P.figure(1, 2, h=2.8, title=f"bnosh3: equilibrating time vs V ({P.R.scale} scale)")
V, te = [], []
for e in P.entries():
    a = P.result(e.scene, "energy")["energy"].attrs
    V.append(P.scene(e.scene).V)
    te.append(float(a["t_e"]) if str(a.get("tangent", "")) == "found" else np.nan)
V, te = np.array(V), np.array(te)
P.data.put("V", V, "rad/s")
P.data.put("t_e", te, "s")
a0 = ax[0, 0]
a0.loglog(V, te, "o", mfc="white", color="k", label="simulations")
f = P.fit("bnosh3-te")
if f is not None:
    inv = f["fit/inverse"].attrs
    xs = np.geomspace(V.min() / 1.3, V.max() * 1.3, 50)
    a0.loglog(xs, inv["a"] / xs, "k-", lw=1, label=f"$t_e = a/V$, a = {inv['a']:.3g}±{inv['a_error']:.2g} rad")
    P.data.put("fit/x", xs, "rad/s")
    P.data.put("fit/t_e", inv["a"] / xs, "s", a=float(inv["a"]), a_error=float(inv["a_error"]))
    if "fit/power_law" in f:
        pl = f["fit/power_law"].attrs
        note(a0, f"power law: b = {pl['b']:.2f}±{pl['b_error']:.2f}", loc=(0.03, 0.08))
else:
    fit_failed(P, a0, "bnosh3-te")
sweep_ticks(a0.xaxis, V)
a0.set_xlabel("V [rad/s]")
a0.set_ylabel(r"$t_e$ [s]")
a0.legend(loc="upper right" if f is not None else "lower right")
a0.set_title("(a) equilibrating time", loc="left")
a1 = ax[0, 1]
a1.semilogx(V, V * te, "o", mfc="white", color="k")
sweep_ticks(a1.xaxis, V)
P.data.put("strain", V * te, "rad")
a1.set_xlabel("V [rad/s]")
a1.set_ylabel(r"strain $V t_e$ [rad]")
a1.set_ylim(bottom=0)
a1.set_title("(b) strain to steady state", loc="left")
P.save(fig)
