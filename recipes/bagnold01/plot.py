#!/usr/bin/python3
"""bagnold01: constant-pressure runs vs shear rate V: (a) volume fraction nu from the settled
bottom-wall position (fit cp, power law when >= 3 runs); (b) velocity profiles against y in <d>
(the bin number on the right); (c) bottom-wall normal stress PDFs, square sensors, dt = dtau =
T_w/25, steady window; (d) scaled energy (light: raw, dark: smoothed). The legend below names
each run's colour."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, note, sweep_panels, sweep_ticks  # noqa: E402

P = Plot("bagnold01")
fig, ax = P.figure(2, 2, h=2.6, title=f"bagnold01: constant pressure ({P.R.scale} scale)")
f = P.fit("bagnold01-cp")
a = ax[0, 0]
if f is not None:
    x, y, err = (f[f"fit/{k}"][()] for k in ("x", "y", "y_error"))
    a.errorbar(x, y, yerr=err, fmt="o", color="k", mfc="white", ms=4, label="simulations")
    a.set_xscale("log")
    sweep_ticks(a.xaxis, x)
    P.data.put("a/V", x, "rad/s")
    P.data.put("a/nu", y, "1")
    P.data.put("a/nu_error", err, "1")
    if "fit/power_law" in f:
        pl = f["fit/power_law"].attrs
        xs = np.geomspace(x.min(), x.max(), 50)
        a.plot(xs, pl["a"] * xs ** pl["b"], "k-", lw=0.8,
               label=f"$\\nu = a V^b$, b = {pl['b']:.3f}±{pl['b_error']:.2g}")
    a.legend(loc="best")
else:
    note(a, "fit failed:\n" + P.fit_error("bagnold01-cp")[:60])
a.set_xlabel("V [rad/s]")
a.set_ylabel(r"$\nu$")
a.set_title("(a) volume fraction", loc="left")
handles = sweep_panels(P, (ax[0, 1], ax[1, 0], ax[1, 1]), P.entries())
P.legend(fig, handles, ncol=4)
P.save(fig)
