#!/usr/bin/python3
"""time_sig: bottom-wall stress signals of one square sensor (the one with most contacts) over an
interval of up to 2 s of the steady window: normal sigma_n/<sigma_n> (top row) and tangential
sigma_t/<sigma_t> (second row); third row: auto-correlation <s_n(t0) s_n(t0+t)> and
cross-correlation <s_n(t0) s_t(t0+t)> averaged over t0 and sensors (uncorrelated value 1; the
log axis from 10^-3: below it, the rare contacts of a short run give no correlation); bottom row:
the paper's inset of (b), the same on a ten times longer time scale, as a panel of its own (an
inset is too small for its labels at the printed size), and the legend naming the lines."""
import os
import sys

import numpy as np
from matplotlib.lines import Line2D

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter  # noqa: E402

FLOOR = 1e-3  # the correlation axes' lower end


def correlation_panel(a, lag, nn, nt, lw=0.9):
    a.plot(lag, nn, "-", lw=lw, color="k")
    a.plot(lag, nt, "--", lw=lw, color="tab:red")
    a.axhline(1, color="0.5", lw=0.5)
    a.set_xlabel("lag t [s]")
    a.set_ylabel("correlation")
    a.set_yscale("log")
    pos = np.concatenate([nn[nn > 0], nt[nt > 0]])
    if len(pos):
        a.set_ylim(max(FLOOR, 0.5 * float(pos.min())), 2 * float(pos.max()))


P = Plot("time_sig")
span = float(P.params["signal"])
fig, ax = P.figure(4, 4, h=1.75, title=f"time_sig: stress signals and correlations ({P.R.scale} scale)")
for i, e in enumerate(P.entries()):
    res = P.result(e.scene, "stress-bottom-square1.09-dt0.1Tw")
    s = res["stress"]
    t = s["t"][()]
    count = s["count"][()]
    k = int(np.argmax((count > 0).sum(axis=1)))
    m = t < t[0] + span
    for j, (comp, mean_key) in enumerate((("sigma_n", "mean_sigma_n"), ("sigma_t", "mean_sigma_t"))):
        y = s[comp][k][m] / float(s.attrs[mean_key])
        ax[j, i].plot(t[m], y, lw=0.5, color="k")
        ax[j, i].set_xlabel("t [s]")
        sym = "n" if j == 0 else "t"
        ax[j, i].set_ylabel(rf"$\sigma_{sym}/\langle\sigma_{sym}\rangle$")
        P.data.put(f"{e.key}/t", t[m], "s", sensor=k)
        P.data.put(f"{e.key}/{comp}_scaled", y, "1", sensor=k)
    letter(ax[0, i], i, e.legend.replace(", ", ",\n"))
    c = P.result(e.scene, "corr-bottom")["corr"]
    lag, nn, nt = c["lag"][()], c["nn"][()], c["nt"][()]
    correlation_panel(ax[2, i], lag, nn, nt)
    P.data.put(f"{e.key}/corr/lag", lag, "s")
    P.data.put(f"{e.key}/corr/nn", nn, "1")
    P.data.put(f"{e.key}/corr/nt", nt, "1")
    if e.key == "b":
        # The inset of (b): the correlation functions on a ten times longer time scale.
        c = P.result(e.scene, "corr-bottom-long")["corr"]
        lag, nn, nt = c["lag"][()], c["nn"][()], c["nt"][()]
        gs = ax[3, 0].get_gridspec()
        for a in ax[3]:
            a.remove()
        long_ax = fig.add_subplot(gs[3, 0:2])
        correlation_panel(long_ax, lag, nn, nt)
        long_ax.set_title(f"(b) {e.legend}: ten times longer lags", loc="left")
        P.data.put(f"{e.key}/corr_long/lag", lag, "s")
        P.data.put(f"{e.key}/corr_long/nn", nn, "1")
        P.data.put(f"{e.key}/corr_long/nt", nt, "1")
        key_ax = fig.add_subplot(gs[3, 2:])
        key_ax.axis("off")
        key_ax.legend([Line2D([], [], color="k", lw=0.9), Line2D([], [], color="tab:red", ls="--", lw=0.9),
                       Line2D([], [], color="0.5", lw=0.5)],
                      [r"$\langle\tilde\sigma_n(t_0)\,\tilde\sigma_n(t_0+t)\rangle$",
                       r"$\langle\tilde\sigma_n(t_0)\,\tilde\sigma_t(t_0+t)\rangle$", "uncorrelated: 1"],
                      loc="center", frameon=False)
P.save(fig)
