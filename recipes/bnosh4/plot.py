#!/usr/bin/python3
"""bnosh4: delayed dynamics (elastic side walls, V = 10 rad/s, mu_w of both horizontal walls
varied). (a), (b) velocity and volume fraction profiles at the lowest mu_w in the metastable
window (open symbols) and in the steady state (filled) against y in <d> (the bin number on the
right); (c) scaled energy for up to four mu_w (light: raw, dark: smoothed; the colours named in
the legend below); (d) transition time t_c vs mu_w with the fit t_c = a/(mu - mu_c)^2."""
import os
import sys

import numpy as np
from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import COLORS, Plot, energy_panel, fit_failed, position_axis  # noqa: E402

P = Plot("bnosh4")
runs = P.entries()
fig, ax = P.figure(2, 2, h=2.7, title=f"bnosh4: delayed dynamics ({P.R.scale} scale)")
e0 = runs[0]
t0, t1 = P.params["meta_window"]
for j, (field, sym) in enumerate((("vtheta_scaled", r"$v_\theta/(\Omega_{top}\rho)$"), ("nu", r"$\nu$"))):
    a = ax[0, j]
    for name, filled, text in (("profiles-meta", False, f"metastable,\n$t$ in [{t0}, {t1}] s"),
                               ("profiles", True, "steady state")):
        r = P.result(e0.scene, name)
        edges = r["profiles/y_edges"][()]
        y = 0.5 * (edges[1:] + edges[:-1])
        v = r[f"profiles/steady/y_{field}"][()]
        a.plot(v, y, "^-" if field != "nu" else "o-", color="k", mfc="k" if filled else "white", label=text)
        P.data.put(f"{'ab'[j]}/{name}/y_{field}", v, "1", t_from=float(r["profiles/steady"].attrs["t_from"]),
                   t_to=float(r["profiles/steady"].attrs["t_to"]))
        P.data.put(f"{'ab'[j]}/{name}/y_centre", y, "<d>")
    a.set_xlabel(sym)
    a.set_xlim(left=min(0.0, a.dataLim.x0 * 1.05))
    position_axis(a, edges, "y")
    a.set_title(f"({'ab'[j]}) {e0.legend}", loc="left")
    a.legend(loc="best")
for i, e in enumerate(runs[:4]):
    energy_panel(P, ax[1, 0], e, label=e.legend, color=COLORS[i], steady=False)
ax[1, 0].set_title("(c) scaled energy", loc="left")
# the runs' colours below the panels: inside (c) the legend covers a rise wherever it goes
h = ax[1, 0].get_legend_handles_labels()[0]
P.legend(fig, h + [Line2D([], [], lw=0.6, color="0.6", label="(c) raw: light"),
                   Line2D([], [], lw=1.0, color="0.2", label="(c) smoothed: dark")], ncol=3)
a = ax[1, 1]
f = P.fit("bnosh4-transition")
mu, tc = [], []
for e in runs:
    at = P.result(e.scene, "energy")["energy"].attrs
    mu.append(float(P.scene(e.scene).value("top.mu")))
    tc.append(float(at["t_c"]) if str(at.get("tangent", "")) == "found" else np.nan)
mu, tc = np.array(mu), np.array(tc)
a.plot(mu, tc, "o", mfc="white", color="k", label="simulations")
P.data.put("d/mu_w", mu, "1")
P.data.put("d/t_c", tc, "s")
if f is not None:
    tr = f["fit/transition"].attrs
    xs = np.linspace(max(tr["mu_c"] + 0.02, mu.min() - 0.02), mu.max() + 0.02, 100)
    ys = tr["a"] / (xs - tr["mu_c"]) ** 2
    a.plot(xs, ys, "k-", lw=1, label=f"$a/(\\mu_w-\\mu_c)^2$: a = {tr['a']:.3g} s,\n"
                                     f"$\\mu_c$ = {tr['mu_c']:.3f}±{tr['mu_c_error']:.2g}")
    P.data.put("d/fit_mu", xs, "1")
    P.data.put("d/fit_t_c", ys, "s", a=float(tr["a"]), mu_c=float(tr["mu_c"]))
else:
    fit_failed(P, a, "bnosh4-transition")
a.set_xlim(mu.min() - 0.05, mu.max() + 0.05)
a.set_xlabel(r"$\mu_w$")
a.set_ylabel(r"$t_c$ [s]")
a.set_ylim(bottom=0)
a.legend(loc="upper right" if f is not None else "lower right")
a.set_title("(d) transition time", loc="left")
P.save(fig)
