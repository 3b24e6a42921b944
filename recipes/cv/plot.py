#!/usr/bin/python3
"""cv: constant-volume runs (glued particles, no oscillations) vs shear rate V: (a) mean normal
stress on the bottom wall (eq. avs, steady window) vs V, log-log, nu = 40 % (circles) and 50 %
(triangles) with the Bagnold fits <sigma> = a V^b; at nu = 40 %: (b) velocity profiles against y
in <d> (the bin number on the right), (c) bottom-wall stress PDFs (square sensors, dt = T_w/25),
(d) scaled energy (light: raw, dark: smoothed). The legend below names each run's colour."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import STRESS_UNIT, Plot, note, sweep_panels, sweep_ticks  # noqa: E402

P = Plot("cv")
nus = [g for g in P.fig.groups]
fig, ax = P.figure(2, 2, h=2.6, title=f"cv: constant volume, Bagnold scaling ({P.R.scale} scale)")
a = ax[0, 0]
failed, Vs = [], []
for k, g in enumerate(nus):
    nu = g.split("=")[1]
    name = f"cv-bagnold-nu{nu}"
    f = P.fit(name)
    marker = "o^sd"[k % 4]
    if f is None:
        failed.append(f"ν = {nu}: fit failed: {P.fit_error(name)[:40]}")
        continue
    x, y, err = (f[f"fit/{q}"][()] for q in ("x", "y", "y_error"))
    Vs.extend(x)
    pl = f["fit/power_law"].attrs
    a.errorbar(x, y, yerr=err, fmt=marker, color="k", mfc="white", ms=4,
               label=f"ν = {float(nu):.0%}: b = {pl['b']:.2f}±{pl['b_error']:.2f}")
    xs = np.geomspace(x.min() / 1.2, x.max() * 1.2, 50)
    a.plot(xs, pl["a"] * xs ** pl["b"], "k-", lw=0.8)
    P.data.put(f"a/nu{nu}/V", x, "rad/s")
    P.data.put(f"a/nu{nu}/sigma", y, "rho_s <d>^2/s^2")
    P.data.put(f"a/nu{nu}/sigma_error", y - y + err, "rho_s <d>^2/s^2")
    P.data.put(f"a/nu{nu}/fit", pl["a"] * xs ** pl["b"], "rho_s <d>^2/s^2", a=float(pl["a"]),
               a_error=float(pl["a_error"]), b=float(pl["b"]), b_error=float(pl["b_error"]))
    P.data.put(f"a/nu{nu}/fit_V", xs, "rad/s")
if failed:
    note(a, "\n".join(failed), loc=(0.03, 0.03), va="bottom")
a.set_xscale("log")
a.set_yscale("log")
if Vs:
    sweep_ticks(a.xaxis, Vs)
    h, lab = a.get_legend_handles_labels()
    lo, hi = a.get_ylim()
    a.set_ylim(lo, hi * (hi / lo) ** 0.4)  # room above the data for the legend
    a.legend(h + a.plot([], [], "k-", lw=0.8), lab + [r"fit $\langle\sigma_n\rangle = a V^b$"], loc="upper left")
a.set_xlabel("V [rad/s]")
a.set_ylabel(r"$\langle\sigma_n\rangle$ [" + STRESS_UNIT + "]")
a.set_title("(a) Bagnold scaling", loc="left")
handles = sweep_panels(P, (ax[0, 1], ax[1, 0], ax[1, 1]), P.entries(nus[0]))
P.legend(fig, handles, ncol=4)
P.save(fig)
