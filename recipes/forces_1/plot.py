#!/usr/bin/python3
"""forces_1: PDFs of the non-zero normal stresses on the top (left column) and bottom (right) wall
of the four typical cells (rows (a)-(d)), square sensors d_s = 1.09, dt = T_w/10, steady window;
solid lines: the least-squares fit of P_nz = c s^n exp(-s/sigma0) (as the paper), dashed: maximum
likelihood. Each panel gives the least-squares n, sigma0, <sigma~>_nz and the mean stress
<sigma_n>; the legend below names each line."""
import os
import sys

import numpy as np
from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import STRESS_UNIT, Plot, letter, nfit_density, pdf_panel  # noqa: E402

P = Plot("forces_1")
fig, ax = P.figure(4, 2, h=2.0, title=f"forces_1: normal stress PDFs, $\\langle\\sigma_n\\rangle$ in "
                   f"{STRESS_UNIT} ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    for j, wall in enumerate(("top", "bottom")):
        a = ax[i, j]
        res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
        pdf_panel(P, a, res, f"{e.key}/{wall}", fit="lsq", annotate="mean")
        if "nfit/mle" in res:
            f = res["nfit/mle"].attrs
            g = res["pdf/normal"]
            edges = g["edges"][()]
            xs = np.linspace(max(edges[0], 1e-3), edges[-1], 300)
            a.semilogy(xs, nfit_density(xs, float(f["n"]), float(f["sigma0"])), "k--", lw=0.8)
            P.data.put(f"{e.key}/{wall}/fit_mle/n", float(f["n"]), "1", n_error=float(f["n_error"]))
        letter(a, i, f"{wall} wall, {e.legend}")
P.legend(fig, [Line2D([], [], ls="", marker="o", ms=3, color="k", label="simulation"),
               Line2D([], [], ls="-", lw=1, color="k", label="least-squares n-fit"),
               Line2D([], [], ls="--", lw=0.8, color="k", label="maximum-likelihood n-fit")])
P.save(fig)
