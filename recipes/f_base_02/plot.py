#!/usr/bin/python3
"""f_base_02: (a) PDF of the stress on the whole bottom wall (A_s = A_base, dt = dtau = T_w/25)
in the constant-pressure run (circles) and the constant-volume run gb (a) (triangles);
(b) bottom-wall velocity v_b of the CP run during 50 control intervals late in the run
(/controller); (c) the paper's three sets of the CP stresses, one per phase of the wall's motion
(moving up, staying put, moving down): the stress of each control interval (the controller's
sigma measured at the interval's end, /controller row k+1) under the velocity the wall had in it
(row k), over the steady part, each set's PDF of sigma/<sigma> and its mean."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, note, pdf_panel  # noqa: E402

P = Plot("f_base_02")
fig, ax = P.figure(2, 2, h=2.6, title=f"f_base_02: constant pressure vs constant volume ({P.R.scale} scale)")
(cp, cv) = P.entries()
widths = {}
for e, marker in ((cp, "o"), (cv, "^")):
    res = P.result(e.scene, "stress-bottom-wall-dt0.04Tw")
    pdf_panel(P, ax[0, 0], res, f"a/{e.key}", fit=None, marker=marker, filled=e is cv,
              label=e.legend, xlabel=e is cp)
    widths[e.key] = float(res["summary"].attrs["width"])
    P.data.put(f"a/{e.key}/width", widths[e.key], "1")
ax[0, 0].set_yscale("linear")
ax[0, 0].set_ylim(bottom=0)
ax[0, 0].set_ylabel(r"$P(\tilde\sigma)$")
ax[0, 0].legend(loc="upper right")
note(ax[0, 0], f"width CP = {widths['cp']:.3g}\nwidth CV = {widths['cv']:.3g}\n"
     f"(CP-CV)/CV = {(widths['cp'] - widths['cv']) / widths['cv']:.2f}")
ax[0, 0].set_title(r"(a) whole bottom wall, $\Delta t = T_w/25$", loc="left")
ctl = P.run(cp.scene).controller(["t", "vb", "sigma"])
t, vb = ctl["t"], ctl["vb"]
a = ax[0, 1]
n = int(P.params.get("samples", 50))
if len(t):
    t, vb = t[-n:], vb[-n:]
    a.step(t, vb, where="post", color="k", lw=0.9)
else:
    note(a, "no /controller rows: the stress-controlled wall did not run")
P.data.put("b/t", t, "s")
P.data.put("b/vb", vb, "<d>/s")
a.set_xlabel("t [s]")
a.set_ylabel(r"$v_b$ [$\langle d\rangle$/s]")
a.set_title(f"(b) bottom-wall velocity, last {n} Δτ", loc="left")

# (c) The stresses by the phase of the wall's motion (steady part: the last steady_fraction).
a = ax[1, 0]
t, vb, sigma = ctl["t"], ctl["vb"], ctl["sigma"]
if len(t) > 2:
    steady = t[:-1] >= t[-1] - float(P.R.conf["steady_fraction"]) * (t[-1] - t[0])
    v_in, s_of = vb[:-1][steady], sigma[1:][steady]  # interval k: its velocity, its stress
    mean = s_of.mean() if len(s_of) else np.nan
    edges = np.linspace(0.0, 3.0, 31)
    for name, pick, marker in (("up", v_in > 0, "^"), ("put", v_in == 0, "o"), ("down", v_in < 0, "v")):
        x = s_of[pick] / mean
        if len(x):
            dens, _ = np.histogram(x, bins=edges, density=False)
            dens = dens / (len(s_of) * np.diff(edges))  # each set's share of all the intervals
            mid = 0.5 * (edges[1:] + edges[:-1])
            a.plot(mid, dens, marker + "-", ms=3, lw=0.8,
                   label=f"{name}: {len(x)} Δτ, {x.mean():.2f}")
            P.data.put(f"c/{name}/x", mid, "1")
            P.data.put(f"c/{name}/density", dens, "1")
            P.data.put(f"c/{name}/mean", float(x.mean()), "1", intervals=int(len(x)))
    # the legend in the fourth slot: inside (c) it would cover the histograms
    ax[1, 1].legend(*a.get_legend_handles_labels(), loc="center left", frameon=False,
                    title="(c) the wall's phase: its intervals,\n"
                          r"$\langle\sigma_n\rangle_\mathrm{phase}/\langle\sigma_n\rangle$")
else:
    note(a, "fewer than three /controller rows")
a.set_xlabel(r"$\sigma_n/\langle\sigma_n\rangle$ (one Δτ)")
a.set_ylabel("share of intervals per unit")
a.set_title("(c) CP stresses by wall phase", loc="left")
ax[1, 1].axis("off")
P.save(fig)
