#!/usr/bin/python3
"""f_base_02: (a) PDF of the stress on the whole bottom wall (A_s = A_base, dt = dtau = T_w/25)
in the constant-pressure run (circles) and the constant-volume run gb (a) (triangles);
(b) bottom-wall velocity v_b of the CP run during 50 control intervals late in the run
(/controller)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, note, pdf_panel  # noqa: E402

P = Plot("f_base_02")
fig, ax = P.figure(1, 2, w=3.0, h=2.4, title=f"f_base_02: constant pressure vs constant volume ({P.R.scale} scale)")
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
ax[0, 0].set_title("(a) whole bottom wall, dt = T_w/25", loc="left")
ctl = P.run(cp.scene)["controller"]
t, vb = ctl["t"][()], ctl["vb"][()]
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
P.save(fig)
