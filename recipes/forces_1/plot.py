#!/usr/bin/python3
"""forces_1: PDFs of the non-zero normal stresses on the top (upper row) and bottom (lower row)
wall, square sensors d_s = 1.09, dt = T_w/10, steady window; solid lines: the least-squares fit of
P_nz = c s^n exp(-s/sigma0) (as the paper), dashed: maximum likelihood."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter, nfit_density, pdf_panel  # noqa: E402

P = Plot("forces_1")
fig, ax = P.figure(2, 4, w=2.6, title=f"forces_1: normal stress PDFs ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    for j, wall in enumerate(("top", "bottom")):
        res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
        pdf_panel(P, ax[j, i], res, f"{e.key}/{wall}", fit="lsq")
        if "nfit/mle" in res:
            f = res["nfit/mle"].attrs
            g = res["pdf/normal"]
            edges = g["edges"][()]
            xs = np.linspace(max(edges[0], 1e-3), edges[-1], 300)
            ax[j, i].semilogy(xs, nfit_density(xs, float(f["n"]), float(f["sigma0"])), "k--", lw=0.7)
            P.data.put(f"{e.key}/{wall}/fit_mle/n", float(f["n"]), "1", n_error=float(f["n_error"]))
        letter(ax[j, i], i, f"{wall}: {e.legend}")
P.save(fig)
