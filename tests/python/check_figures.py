"""The figure rules of the recipes (docs/figures.md), for tests/test_recipes.cpp.

usage: check_figures.py rules RECIPES_DIR
    plotlib.check_print refuses each kind of unreadable figure (text under 9 pt at the printed
    size, also through a figure wider than the page; an offset text; an axis with tick labels but
    no label; a panel's text outside it; overlapping texts) and passes a readable one.
usage: check_figures.py data FIGURES_DIR
    In every figure's arrays (<label>.h5): a mean diameter is NaN (a gap in the line) exactly
    where its bin holds no centre (count 0) and lies within the particles' diameters
    [d_min, d_max] where it is defined; a velocity profile is NaN exactly where the bin has no
    particle volume (nu not > 0; drawn without nu: never in a bin with centres). Properties of
    the data, not values of a run.

Exit 0 and "ok ..." when everything holds; 1 with every fault.
"""
import os
import sys

import numpy as np


def rules(recipes):
    sys.path.insert(0, recipes)
    import matplotlib.pyplot as plt
    import plotlib

    def figure(width=plotlib.PAGE_WIDTH, **text):
        fig, ax = plt.subplots(1, 2, figsize=(width, 2.5), layout="constrained")
        for a in ax:
            a.plot([0, 1], [0, 1])
            a.set_xlabel("t [s]")
            a.set_ylabel("y [m]")
        return fig, ax

    faults = []

    def expect(name, fig, refused, why=""):
        try:
            plotlib.check_print(fig, name)
            if refused:
                faults.append(f"{name}: accepted")
        except ValueError as e:
            if not refused:
                faults.append(f"{name}: refused: {e}")
            elif why not in str(e):
                faults.append(f"{name}: refused without naming {why!r}: {e}")
        plt.close(fig)

    fig, ax = figure()
    ax[0].set_title("(a) readable", loc="left")
    ax[0].text(0.5, 0.5, "a note", transform=ax[0].transAxes)
    expect("readable", fig, refused=False)

    fig, ax = figure()
    ax[0].text(0.1, 0.5, "small", fontsize=plotlib.MIN_PT - 0.5, transform=ax[0].transAxes)
    expect("small text", fig, refused=True, why="'small' is 8.5 pt")

    fig, ax = figure()
    ax[1].tick_params(labelsize=8)
    expect("small tick labels", fig, refused=True, why="pt printed")

    # twice the page's width: printed at half size, so 10-pt text is 5 pt
    fig, ax = figure(width=2 * plotlib.PAGE_WIDTH)
    for a in ax:
        a.tick_params(labelsize=10)
        a.xaxis.label.set_size(10)
        a.yaxis.label.set_size(10)
    expect("too wide", fig, refused=True, why="5 pt printed")

    fig, ax = figure()
    ax[0].plot([0, 1], [3e7, 3.1e7])
    expect("offset text", fig, refused=True, why="offset text")

    fig, ax = figure()
    ax[1].set_ylabel("")
    expect("no label", fig, refused=True, why="no label")

    fig, ax = figure()
    ax[0].text(0.8, 0.5, "a note running out of its panel", transform=ax[0].transAxes)
    expect("outside the panel", fig, refused=True, why="outside the panel")

    fig, ax = figure()
    ax[0].text(0.1, 0.5, "one note", transform=ax[0].transAxes)
    ax[0].text(0.15, 0.5, "another", transform=ax[0].transAxes)
    expect("overlap", fig, refused=True, why="overlap")

    fig, ax = figure()
    ins = ax[0].inset_axes([0.5, 0.5, 0.4, 0.4])
    ins.plot([0, 1], [0, 1])
    ins.tick_params(labelsize=9)
    expect("inset without labels", fig, refused=True, why="no label")
    return faults, "the rules refuse 8 unreadable figures and pass a readable one"


def data(figures):
    faults, checked, gaps = [], 0, 0
    import h5py

    for name in sorted(os.listdir(figures)):
        if not name.endswith(".h5"):
            continue
        with h5py.File(os.path.join(figures, name), "r") as f:
            sets = {}

            def keep(k, obj):
                if isinstance(obj, h5py.Dataset):
                    sets[k] = obj[()]

            f.visititems(keep)
            for k, d in sets.items():
                base, leaf = k.rsplit("/", 1) if "/" in k else ("", k)
                where = f"{name}:{k}"
                if leaf in ("y_d", "transient_y_d"):
                    count = sets.get(f"{base}/{leaf.replace('_d', '_count')}")
                    if count is None:
                        faults.append(f"{where}: no count beside the mean diameter")
                        continue
                    d_min, d_max = (float(f[k].attrs[a]) for a in ("d_min", "d_max"))
                    d, count = np.asarray(d, float), np.asarray(count, float)
                    if d.shape != count.shape:
                        faults.append(f"{where}: shape {d.shape} against the count's {count.shape}")
                        continue
                    bad = np.isnan(d) != ~(count > 0)
                    if bad.any():
                        faults.append(f"{where}: NaN not exactly where count is 0 at {np.argwhere(bad).tolist()[:5]}")
                    out = np.isfinite(d) & ((d < d_min * (1 - 1e-12)) | (d > d_max * (1 + 1e-12)))
                    if out.any():
                        faults.append(f"{where}: mean diameter {d[out][:3]} outside [{d_min}, {d_max}]")
                    checked += d.size
                    gaps += int(np.isnan(d).sum())
                elif leaf.endswith("vtheta_scaled") and leaf in ("y_vtheta_scaled", "transient_y_vtheta_scaled",
                                                                 "r_vtheta_scaled", "transient_r_vtheta_scaled"):
                    nu = sets.get(f"{base}/{leaf.replace('vtheta_scaled', 'nu')}")
                    v = np.asarray(d, float)
                    if nu is not None:
                        bad = np.isnan(v) != ~(np.asarray(nu, float) > 0)
                        if bad.any():
                            faults.append(f"{where}: NaN not exactly where nu is not > 0 at {np.argwhere(bad).tolist()[:5]}")
                    else:
                        # drawn without its volume fraction: a bin with centres has particle volume
                        count = sets.get(f"{base}/{leaf[:2]}count") if not leaf.startswith("transient") else None
                        if count is None:
                            continue
                        bad = np.isnan(v) & (np.asarray(count, float) > 0)
                        if bad.any():
                            faults.append(f"{where}: NaN in a bin with centres at {np.argwhere(bad).tolist()[:5]}")
                    checked += v.size
                    gaps += int(np.isnan(v).sum())
    if not checked:
        faults.append(f"{figures}: no profile arrays to check")
    return faults, f"{checked} profile values checked, {gaps} of them gaps (bins without particles)"


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in ("rules", "data"):
        print(__doc__)
        sys.exit(2)
    faults, summary = (rules if sys.argv[1] == "rules" else data)(sys.argv[2])
    for f in faults:
        print("FAIL:", f)
    if faults:
        sys.exit(1)
    print("ok:", summary)


if __name__ == "__main__":
    main()
