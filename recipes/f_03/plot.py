#!/usr/bin/python3
"""f_03: constant-pressure run (glued particles, no oscillations), square sensors d_s = 1.09,
dt = T_w/10: normal stress PDFs on (a) the top and (b) the bottom wall with the n-fit, tangential
PDFs on (c) the top and (d) the bottom wall."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter, pdf_panel  # noqa: E402

P = Plot("f_03")
e = P.entries()[0]
fig, ax = P.figure(1, 4, w=2.3, h=2.3, title=f"f_03: constant-pressure stress PDFs ({P.R.scale} scale)")
for i, (wall, comp) in enumerate((("top", "normal"), ("bottom", "normal"), ("top", "tangential"),
                                  ("bottom", "tangential"))):
    res = P.result(e.scene, f"stress-{wall}-square1.09-dt0.1Tw")
    pdf_panel(P, ax[0, i], res, f"{'abcd'[i]}", component=comp, fit="lsq",
              marker="o" if comp == "normal" else "^")
    letter(ax[0, i], i, f"{wall} wall, {comp}")
P.save(fig)
