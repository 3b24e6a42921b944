#!/usr/bin/python3
"""time_sig: bottom-wall stress signals of one square sensor (the one with most contacts) over an
interval of up to 2 s of the steady window: normal sigma_n/<sigma_n> (top row) and tangential
sigma_t/<sigma_t> (middle); bottom row: auto-correlation <s_n(t0) s_n(t0+t)> and
cross-correlation <s_n(t0) s_t(t0+t)> averaged over t0 and sensors (uncorrelated value 1), with
the paper's inset in (b): the same on a ten times longer time scale."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from plotlib import Plot, letter  # noqa: E402

P = Plot("time_sig")
span = float(P.params["signal"])
fig, ax = P.figure(3, 4, w=2.3, title=f"time_sig: stress signals and correlations ({P.R.scale} scale)")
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
    letter(ax[0, i], i, e.legend)
    c = P.result(e.scene, "corr-bottom")["corr"]
    lag, nn, nt = c["lag"][()], c["nn"][()], c["nt"][()]
    a = ax[2, i]
    a.plot(lag, nn, "-", lw=0.9, color="k", label=r"$\langle\tilde\sigma_n\tilde\sigma_n\rangle$")
    a.plot(lag, nt, "--", lw=0.9, color="tab:red", label=r"$\langle\tilde\sigma_n\tilde\sigma_t\rangle$")
    a.axhline(1, color="0.5", lw=0.5)
    a.set_xlabel("lag t [s]")
    a.set_ylabel("correlation")
    a.set_yscale("log")
    P.data.put(f"{e.key}/corr/lag", lag, "s")
    P.data.put(f"{e.key}/corr/nn", nn, "1")
    P.data.put(f"{e.key}/corr/nt", nt, "1")
    if e.key == "b":
        # The inset of (b): the correlation functions on a ten times longer time scale.
        c = P.result(e.scene, "corr-bottom-long")["corr"]
        lag, nn, nt = c["lag"][()], c["nn"][()], c["nt"][()]
        ins = a.inset_axes([0.45, 0.45, 0.5, 0.45])
        ins.plot(lag, nn, "-", lw=0.7, color="k")
        ins.plot(lag, nt, "--", lw=0.7, color="tab:red")
        ins.axhline(1, color="0.5", lw=0.4)
        ins.set_yscale("log")
        ins.tick_params(labelsize=5)
        ins.set_title("longer lags", fontsize=5.5)
        P.data.put(f"{e.key}/corr_long/lag", lag, "s")
        P.data.put(f"{e.key}/corr_long/nn", nn, "1")
        P.data.put(f"{e.key}/corr_long/nt", nt, "1")
ax[2, 0].legend(loc="upper right")
P.save(fig)
