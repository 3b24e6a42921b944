#!/usr/bin/python3
"""forces_2: PDFs of the non-zero tangential stresses (filled triangles) on the top (upper row)
and bottom (lower row) wall, sigma~ = sigma_t/<sigma_t> (<sigma_t> > 0 on top, < 0 on the
bottom); the normal stress PDFs of forces_1 replotted as open circles."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter, pdf_panel  # noqa: E402

P = Plot("forces_2")
fig, ax = P.figure(2, 4, w=2.6, title=f"forces_2: tangential stress PDFs ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    for j, wall in enumerate(("top", "bottom")):
        res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
        pdf_panel(P, ax[j, i], res, f"{e.key}/{wall}", component="normal", fit=None, marker="o",
                  filled=False, color="0.4", label="normal", xlabel=False)
        pdf_panel(P, ax[j, i], res, f"{e.key}/{wall}", component="tangential", fit=None, marker="^",
                  label="tangential")
        letter(ax[j, i], i, f"{wall}: {e.legend}")
ax[0, 0].legend(loc="upper right")
P.save(fig)
