#!/usr/bin/python3
"""forces_2: PDFs of the non-zero tangential stresses (filled triangles) on the top (left column)
and bottom (right) wall of the four typical cells (rows (a)-(d)), sigma~ = sigma_t/<sigma_t>
(<sigma_t> > 0 on top, < 0 on the bottom); the normal stress PDFs of forces_1 replotted as open
circles. The legend below names each line."""
import os
import sys

from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter, pdf_panel  # noqa: E402

P = Plot("forces_2")
fig, ax = P.figure(4, 2, h=2.0, title=f"forces_2: tangential stress PDFs ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    for j, wall in enumerate(("top", "bottom")):
        a = ax[i, j]
        res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
        pdf_panel(P, a, res, f"{e.key}/{wall}", component="normal", fit=None, marker="o",
                  filled=False, color="0.4", label="normal", xlabel=False)
        pdf_panel(P, a, res, f"{e.key}/{wall}", component="tangential", fit=None, marker="^",
                  label="tangential", xlabel=False)
        a.set_xlabel(r"$\tilde\sigma = \sigma/\langle\sigma\rangle$")
        a.set_ylabel(r"$P_{nz}(\tilde\sigma)$")
        letter(a, i, f"{wall} wall, {e.legend}")
P.legend(fig, [Line2D([], [], ls="", marker="^", ms=3, color="k", label=r"tangential, $\sigma_t/\langle\sigma_t\rangle$"),
               Line2D([], [], ls="", marker="o", ms=3, color="0.4", mfc="white", label=r"normal, $\sigma_n/\langle\sigma_n\rangle$")])
P.save(fig)
