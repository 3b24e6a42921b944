"""Plotting shared by the figure scripts recipes/<label>/plot.py (run with /usr/bin/python3).

A figure script is

    from plotlib import Plot, ...
    P = Plot("gb")                 # parses --scale, --results, --bindir, --out; finds its inputs
    fig, axes = P.figure(3, 4)
    profile_panel(P, axes[0, 0], entry)
    ...
    P.save(fig)                    # <out>.png, <out>.pdf and <out>.h5 (every plotted array)

Every helper that draws also records what it drew in P.data under a key, so the HDF5 file beside
each figure holds the plotted arrays with their units. Run files are read with the Python reader
(python/shearcell, docs/python.md), analysis results with h5py.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.text  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import registry  # noqa: E402

sys.path.insert(0, os.path.join(registry.ROOT, "python"))
import shearcell  # noqa: E402

STRESS_UNIT = r"$\rho_s\langle d\rangle^2/\mathrm{s}^2$"
PANEL_LETTERS = "abcdefghijklmnop"
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]

# Figures are drawn at the size they are printed (docs/figures.md): a page's text width
# (7.0 in = 178 mm, a two-column journal's; one column: 3.4 in) at most, and no text smaller than
# MIN_PT there. Plot.save refuses a figure that breaks these rules (check_print).
PAGE_WIDTH = 7.0    # in
COLUMN_WIDTH = 3.4  # in
MIN_PT = 9.0        # pt, at the printed size

plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "xtick.labelsize": 9,
                     "ytick.labelsize": 9, "legend.fontsize": 9, "legend.title_fontsize": 9,
                     "figure.titlesize": 10, "legend.handlelength": 1.6, "legend.borderaxespad": 0.3,
                     "legend.labelspacing": 0.25, "legend.handletextpad": 0.4, "legend.borderpad": 0.3,
                     "legend.columnspacing": 1.0, "axes.titlepad": 3.0, "axes.formatter.useoffset": False,
                     "lines.markersize": 3.5, "figure.dpi": 150, "savefig.dpi": 150})


# --------------------------------------------------------------------------------------------
# Data written beside the figure

class FigureData:
    """Arrays (and scalars) a figure shows, written to <out>.h5: one dataset per name."""

    def __init__(self):
        self.items: dict[str, tuple[np.ndarray, dict]] = {}

    def put(self, name: str, value, units: str = "", **attrs):
        self.items[name] = (np.asarray(value), dict(attrs, units=units))

    def write(self, path: str, root_attrs: dict):
        tmp = path + ".tmp"
        with h5py.File(tmp, "w") as f:
            for k, v in root_attrs.items():
                f.attrs[k] = v
            for name, (arr, attrs) in sorted(self.items.items()):
                if arr.dtype.kind == "U":
                    arr = arr.astype(h5py.string_dtype())
                d = f.create_dataset(name, data=arr)
                for k, v in attrs.items():
                    d.attrs[k] = v
        os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# The figure context

class Plot:
    def __init__(self, label: str):
        ap = argparse.ArgumentParser(description=f"draw figure {label}")
        ap.add_argument("--scale", default="smoke", choices=registry.SCALES)
        ap.add_argument("--results", default="results")
        ap.add_argument("--bindir", help="where shearcell is, for the scenes' configurations "
                        "(default $SHEARCELL_BINDIR or build/bin)")
        ap.add_argument("--out", help="output prefix (default results/<scale>/figures/<label>)")
        a = ap.parse_args()
        self.label = label
        self.R = registry.Registry(a.scale, a.results, bindir=a.bindir)
        self.fig = self.R.figures[label]
        self.params = self.fig.params
        self.out = a.out or self.R.figure_prefix(label)
        self.data = FigureData()
        self._files: dict[str, h5py.File] = {}
        self._runs: dict[str, shearcell.Run] = {}

    def entries(self, group="runs"):
        return self.fig.entries(group)

    def _open(self, path):
        if path not in self._files:
            self._files[path] = h5py.File(path, "r")
        return self._files[path]

    def run(self, scene_id) -> shearcell.Run:
        """The scene's run (shearcell.open_run: its tables as numpy arrays with units)."""
        path = self.R.run_file(scene_id)
        if path not in self._runs:
            self._runs[path] = shearcell.open_run(path)
        return self._runs[path]

    def result(self, scene_id, name) -> h5py.File:
        return self._open(self.R.analysis_file(scene_id, name))

    def fit(self, name):
        """The fit result, or None when the fit failed (then P.fit_error(name) says why)."""
        f = self._open(self.R.fit_file(name))
        return None if "failed" in f.attrs else f

    def fit_error(self, name) -> str:
        return str(self._open(self.R.fit_file(name)).attrs.get("failed", ""))

    def scene(self, scene_id) -> registry.Scene:
        return self.R.scenes[scene_id]

    def figure(self, nrows, ncols, h=1.9, width=PAGE_WIDTH, title=None, **kw):
        """A figure of nrows x ncols panels, `width` in wide (its printed width: the page's, or
        COLUMN_WIDTH for one column), rows h in high, laid out by matplotlib's constrained layout."""
        fig, axes = plt.subplots(nrows, ncols, figsize=(width, h * nrows + 0.35), squeeze=False,
                                 layout="constrained", **kw)
        fig.suptitle(title or f"{self.label} ({self.R.scale} scale)")
        return fig, axes

    def legend(self, fig, handles, labels=None, ncol=None):
        """One legend for the whole figure, below its panels (the lines mean the same in every
        panel): each line style named once."""
        if labels is None:
            labels = [h.get_label() for h in handles]
        ncol = ncol or len(handles)
        # matplotlib fills a legend's columns first: reordered, it reads row by row
        n = len(handles)
        rows = -(-n // ncol)
        order = [r * ncol + c for c in range(ncol) for r in range(rows) if r * ncol + c < n]
        fig.legend([handles[k] for k in order], [labels[k] for k in order], loc="lower center", ncol=ncol,
                   frameon=False, bbox_to_anchor=(0.5, 0.0))

    def save(self, fig):
        os.makedirs(os.path.dirname(os.path.abspath(self.out)), exist_ok=True)
        _plain_minor_log_labels(fig)
        _room_for_legends(fig)
        check_print(fig, self.label)
        fig.savefig(self.out + ".png")
        fig.savefig(self.out + ".pdf")
        inputs = sorted([*self._files, *self._runs])
        self.data.write(self.out + ".h5", {
            "figure": self.label, "scale": self.R.scale, "inputs": "\n".join(inputs),
            "parameters": json.dumps(self.params),
        })
        for f in self._files.values():
            f.close()
        print(f"{self.label}: {self.out}.png")


def letter(ax, i, text=""):
    ax.set_title(f"({PANEL_LETTERS[i]}) {text}".strip(), loc="left")


# --------------------------------------------------------------------------------------------
# Printed size: the rules every figure keeps

def _room_for_legends(fig):
    """Constrained layout does not know the figure-level legends (Plot.legend) of this matplotlib
    (3.6): the panels are laid out above them."""
    if not fig.legends:
        return
    fig.canvas.draw()
    h = max(leg.get_window_extent().height for leg in fig.legends) / fig.bbox.height
    fig.get_layout_engine().set(rect=(0.0, h + 0.01, 1.0, 1.0 - h - 0.01))


class _PlainMinorLog(matplotlib.ticker.LogFormatterSciNotation):
    """A log axis's minor tick labels (matplotlib labels some when the axis spans about a decade
    or less) as plain numbers: 2, 6, 0.3 rather than 2x10^0, 6x10^0, 3x10^-1."""

    def _non_decade_format(self, sign_string, base, fx, usetex):
        return sign_string + f"{float(base) ** fx:.2g}"


def _plain_minor_log_labels(fig):
    for a in _all_axes(fig):
        for axis in (a.xaxis, a.yaxis):
            if type(axis.get_minor_formatter()) is matplotlib.ticker.LogFormatterSciNotation:
                axis.set_minor_formatter(_PlainMinorLog(labelOnlyBase=False))


def _all_axes(fig):
    out, todo = [], list(fig.axes)
    while todo:
        a = todo.pop()
        out.append(a)
        todo.extend(a.child_axes)  # insets and secondary axes
    return out


def check_print(fig, label="figure"):
    """Refuses (ValueError naming each fault) a figure a reader cannot read where it is printed:
    the figure printed at most PAGE_WIDTH wide, every text drawn (ticks, labels, titles, legends,
    notes, tables) at least MIN_PT points; no offset or scale text on an axis (the "1e6" a reader
    must combine with the ticks: the label's unit says it instead); an axis that shows tick
    labels has a label (its quantity, and its unit if it has one); a text of a panel (a note,
    a fit's numbers, a slope label) inside the panel; a legend and every text inside the figure;
    no two texts overlapping."""
    drawn = []
    draw = matplotlib.text.Text.draw

    def record(self, renderer):
        draw(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append((self, self.get_window_extent(renderer)))

    matplotlib.text.Text.draw = record
    try:
        fig.canvas.draw()
    finally:
        matplotlib.text.Text.draw = draw
    scale = min(1.0, PAGE_WIDTH / fig.get_size_inches()[0])
    faults = []
    say = lambda t: repr(t.get_text()[:40])  # noqa: E731
    box = fig.bbox.padded(0.5)
    for t, bb in drawn:
        if t.get_fontsize() * scale < MIN_PT - 1e-9:
            faults.append(f"text {say(t)} is {t.get_fontsize() * scale:.3g} pt printed (< {MIN_PT:g})")
        if not (box.x0 <= bb.x0 and bb.x1 <= box.x1 and box.y0 <= bb.y0 and bb.y1 <= box.y1):
            faults.append(f"text {say(t)} runs outside the figure")
    shown = {id(t) for t, _ in drawn}
    for a in _all_axes(fig):
        for axis, which in ((a.xaxis, "x"), (a.yaxis, "y")):
            if id(axis.get_offset_text()) in shown:
                faults.append(f"{which} axis of panel {a.get_title(loc='left')!r} shows the offset text "
                              f"{axis.get_offset_text().get_text()!r}: put the scale in the label")
            ticks = [lab for lab in axis.get_ticklabels(which="both") if id(lab) in shown]
            if ticks and not axis.get_label_text().strip():
                faults.append(f"{which} axis of panel {a.get_title(loc='left')!r} has tick labels but no label")
        inside = a.bbox.padded(1.0)
        for t in a.texts:
            if id(t) in shown:
                bb = t.get_window_extent()
                if not (inside.x0 <= bb.x0 and bb.x1 <= inside.x1 and inside.y0 <= bb.y0 and bb.y1 <= inside.y1):
                    faults.append(f"text {say(t)} of panel {a.get_title(loc='left')!r} runs outside the panel")
    for leg in [*fig.legends, *(a.get_legend() for a in _all_axes(fig) if a.get_legend())]:
        bb = leg.get_window_extent()
        if not (box.x0 <= bb.x0 and bb.x1 <= box.x1 and box.y0 <= bb.y0 and bb.y1 <= box.y1):
            faults.append(f"a legend ({say(leg.get_texts()[0]) if leg.get_texts() else ''}) runs outside the figure")
    for i, (t, bb) in enumerate(drawn):
        for u, cc in drawn[i + 1:]:
            w = min(bb.x1, cc.x1) - max(bb.x0, cc.x0)
            h = min(bb.y1, cc.y1) - max(bb.y0, cc.y0)
            if w > 0.5 and h > 0.5:
                faults.append(f"texts {say(t)} and {say(u)} overlap")
    if faults:
        raise ValueError(f"{label}: not readable at its printed size ({fig.get_size_inches()[0]:.2f} in wide):\n  "
                         + "\n  ".join(faults))


# --------------------------------------------------------------------------------------------
# Profiles

def _bins(edges):
    return np.arange(1, len(edges))


def _centres(edges):
    return 0.5 * (edges[1:] + edges[:-1])


def _from_zero(ax, axis):
    """Start the x or y range at 0 (below it when something drawn is negative: a small backward
    velocity is data, not to be cut off) and end it just above everything drawn on the panel so
    far (its data limits: every curve, the transients and other runs' too)."""
    lim = ax.dataLim
    low, top = (lim.x0, lim.x1) if axis == "x" else (lim.y0, lim.y1)
    if not (np.isfinite(low) and np.isfinite(top)):
        return
    pad = 0.05 * (max(top, 0.0) - min(low, 0.0)) or 0.05
    lo = low - pad if low < 0 else 0.0
    (ax.set_xlim if axis == "x" else ax.set_ylim)(lo, max(top, 0.0) + pad)


POSITION = {"y": (r"$y$ [$\langle d\rangle$]", "y bin"), "r": (r"$r$ [$\langle d\rangle$]", "shell")}


def position_axis(ax, edges, field="y", left=True, right=True):
    """The vertical axis of a profile: the position (y or r, in <d>) from the first edge to the
    last, with the bin numbers beside it on the right (equal bins: bin k is centred at
    edges[0] + (k - 1/2) dh; inward ticks at every panel's bin numbers). In a row of panels
    sharing it, the position's tick labels and label go on the leftmost (left) and the bin
    numbers and their label on the rightmost (right)."""
    if getattr(ax, "_position_axis", None) is not None:  # a second profile on the panel
        return ax._position_axis
    lo, hi = float(edges[0]), float(edges[-1])
    dh = (hi - lo) / (len(edges) - 1)
    ax.set_ylim(lo, hi)
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(6, steps=[1, 2, 5, 10]))
    pos, binlab = POSITION[field]
    if left:
        ax.set_ylabel(pos)
    else:
        ax.tick_params(labelleft=False)
    sec = ax.secondary_yaxis("right", functions=(lambda y: (y - lo) / dh + 0.5, lambda k: lo + (k - 0.5) * dh))
    n = len(edges) - 1
    step = 1 if n <= 6 else (2 if n <= 12 else max(1, n // 5))
    sec.set_yticks(np.arange(1, n + 1, step))
    sec.tick_params(direction="in", pad=2)
    if right:
        sec.set_ylabel(binlab)
    else:
        sec.tick_params(labelright=False)
    ax._position_axis = sec
    return sec


def share_rows(ax, rows):
    """Panels of each of these rows share their y axis with the row's first panel."""
    for r in rows:
        for a in ax[r, 1:]:
            a.sharey(ax[r, 0])


def profile_panel(P: Plot, ax, entry, analysis="profiles", field="y", transients=True,
                  key=None, velocity=True, density=True, style=None, left=True, right=True):
    """Steady v_theta/(Omega_top rho) (triangles) and nu (circles) against the bin's centre (y or
    r in <d>, the bin number beside it), transient profiles (every twelfth of the run) as a shadow
    of dotted lines. A bin whose mean is undefined (no particle in it: NaN in the result) is a
    gap in the line. field: 'y' or 'r'."""
    res = P.result(entry.scene, analysis)
    key = key or f"{entry.key}/{analysis}"
    edges = res[f"profiles/{field}_edges"][()]
    n = _bins(edges)
    y = _centres(edges)
    st = res["profiles/steady"]
    style = style or {}
    c = style.get("color", "k")
    qty = []
    if velocity:
        qty.append(("vtheta_scaled", "^", "-", r"$v_\theta/(\Omega_{top}\rho)$"))
    if density:
        qty.append(("nu", "o", "--", r"$\nu$"))
    for name, marker, ls, lab in qty:
        if transients:
            tr = res[f"profiles/transient/{field}_{name}"][()]
            for row in tr:
                if np.any(np.isfinite(row)):
                    ax.plot(row, y, ls=":", lw=0.6, color="0.6")
            P.data.put(f"{key}/transient_{field}_{name}", tr, "1")
        v = st[f"{field}_{name}"][()]
        ax.plot(v, y, marker=marker, ls=ls, color=c, lw=1,
                mfc=c if name != "nu" else "white", label=style.get("label", lab))
        P.data.put(f"{key}/{field}_{name}", v, "1")
    P.data.put(f"{key}/{field}_bin", n, "count")
    P.data.put(f"{key}/{field}_centre", y, "<d>")
    P.data.put(f"{key}/{field}_edges", edges, "<d>")
    P.data.put(f"{key}/{field}_count", st[f"{field}_count"][()], "count",
               description="centres per sample in the bin (0: its mean diameter and, without "
                           "particle volume, its velocity are undefined, NaN)")
    ax.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$, $\nu$" if velocity and density else
                  (r"$v_\theta/(\Omega_{top}\rho)$" if velocity else r"$\nu$"))
    _from_zero(ax, "x")
    position_axis(ax, edges, field, left, right)
    return st


def profile_legend(P: Plot, fig, transients=True):
    """The figure legend of the profile panels' line styles."""
    from matplotlib.lines import Line2D
    h = [Line2D([], [], marker="^", ls="-", color="k", lw=1, label=r"$v_\theta/(\Omega_{top}\rho)$, steady"),
         Line2D([], [], marker="o", ls="--", color="k", mfc="white", lw=1, label=r"$\nu$, steady")]
    if transients:
        h.append(Line2D([], [], ls=":", lw=0.8, color="0.5", label="each twelfth of the run"))
    return h


def diameter_panel(P: Plot, ax, entry, analysis="profiles", left=True, right=True):
    """Mean diameter of the centres in each y bin (steady: squares; each twelfth of the run:
    dotted), a gap where a bin holds no centre; the x range is the particles' diameters, where
    every mean lies."""
    res = P.result(entry.scene, analysis)
    edges = res["profiles/y_edges"][()]
    y = _centres(edges)
    tr = res["profiles/transient/y_d"][()]
    for row in tr:
        if np.any(np.isfinite(row)):
            ax.plot(row, y, ls=":", lw=0.6, color="0.6")
    d = res["profiles/steady/y_d"][()]
    ax.plot(d, y, "s-", ms=3, color="k", lw=1)
    cfg = P.run(entry.scene).config
    d_min, d_max = cfg.real("particles.d_min"), cfg.real("particles.d_max")
    P.data.put(f"{entry.key}/y_d", d, "<d>", d_min=d_min, d_max=d_max)
    P.data.put(f"{entry.key}/y_count", res["profiles/steady/y_count"][()], "count")
    P.data.put(f"{entry.key}/transient_y_d", tr, "<d>", d_min=d_min, d_max=d_max)
    P.data.put(f"{entry.key}/transient_y_count", res["profiles/transient/y_count"][()], "count")
    P.data.put(f"{entry.key}/y_centre", y, "<d>")
    ax.set_xlabel(r"$\langle d\rangle_{bin}$ [$\langle d\rangle$]")
    pad = 0.05 * (d_max - d_min) if d_max > d_min else 0.05
    ax.set_xlim(d_min - pad, d_max + pad)
    position_axis(ax, edges, "y", left, right)


# --------------------------------------------------------------------------------------------
# Energy

def energy_panel(P: Plot, ax, entry, key=None, tangent=False, label=None, color=None,
                 steady=True, inset=False):
    """Scaled energy vs time (light: raw, dark: smoothed), the steady level and, with tangent,
    the tangent at maximum slope with t_c and t_e (docs/analysis.md, tangent method)."""
    res = P.result(entry.scene, "energy")
    g = res["energy"]
    t, e, sm = g["t"][()], g["scaled_energy"][()], g["smoothed"][()]
    key = key or f"{entry.key}/energy"
    c = color or "k"
    ax.plot(t, e, lw=0.4, color=c, alpha=0.35)
    ax.plot(t, sm, lw=1.0, color=c, label=label)
    P.data.put(f"{key}/t", t, "s")
    P.data.put(f"{key}/scaled_energy", e, "1")
    P.data.put(f"{key}/smoothed", sm, "1")
    a = g.attrs
    if steady and np.isfinite(a.get("steady", np.nan)):
        ax.axhline(a["steady"], color=c, lw=0.6, ls="--")
        P.data.put(f"{key}/steady", a["steady"], "1", error=a.get("steady_error", np.nan))
    if tangent and str(a.get("tangent", "")) == "found":
        tc, te = float(a["t_c"]), float(a["t_e"])
        ts = np.linspace(tc, te, 2)
        slope = float(a["max_slope"])
        ax.plot(ts, slope * (ts - tc), ls="-.", lw=0.9, color=c)
        ax.plot([tc, te], [0, slope * (te - tc)], "o", ms=3, color=c, mfc="white")
        P.data.put(f"{key}/t_c", tc, "s")
        P.data.put(f"{key}/t_e", te, "s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"scaled energy $\tilde E$")
    _from_zero(ax, "y")
    if inset:
        # the last 5 oscillation periods of the same quantity from /series (every sample): the
        # modulation by the oscillating bottom wall
        run = P.run(entry.scene)
        Tw = run.wall_period
        # upper right, its ticks and label on top: clear of the curve's steady level below
        ins = ax.inset_axes([0.5, 0.42, 0.47, 0.3])
        ins.xaxis.tick_top()
        ins.xaxis.set_label_position("top")
        series = run.series(["t", "scaled_energy"])
        rt, se = series["t"], series["scaled_energy"]
        mm = rt >= rt[-1] - 5 * Tw
        x = (rt[mm] - rt[-1]) / Tw
        ins.plot(x, se[mm], lw=0.6, color=c)
        ins.set_xlim(-5, 0)
        ins.set_xticks([-4, 0])
        ins.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(2))
        ins.set_xlabel(r"$(t-t_{end})/T_w$", labelpad=3)
        ins.set_ylabel(r"$\tilde E$", labelpad=1)
        ins.tick_params(pad=1, length=2)
        P.data.put(f"{key}/inset_t", rt[mm], "s", t_end=float(rt[-1]), wall_period=float(Tw))
        P.data.put(f"{key}/inset_scaled_energy", se[mm], "1")
    return a


def energy_legend(steady=True, tangent=False, raw=True):
    """Handles naming the energy panels' lines (one colour: black)."""
    from matplotlib.lines import Line2D
    h = []
    if raw:
        h.append(Line2D([], [], lw=0.6, color="k", alpha=0.35, label="raw"))
    h.append(Line2D([], [], lw=1.0, color="k", label="smoothed"))
    if steady:
        h.append(Line2D([], [], lw=0.6, ls="--", color="k", label="steady level"))
    if tangent:
        h.append(Line2D([], [], lw=0.9, ls="-.", color="k", label="tangent at the maximum slope"))
        h.append(Line2D([], [], ls="", marker="o", ms=3, color="k", mfc="white", label="$t_c$, $t_e$"))
    return h


# --------------------------------------------------------------------------------------------
# Stress PDFs and n-fits

def pdf_panel(P: Plot, ax, res, key, component="normal", fit="lsq", marker="o", filled=True,
              color="k", label=None, annotate=True, xlabel=True):
    """Log plot of the PDF of non-zero stresses sigma~ = sigma/<sigma> with the fitted
    P_nz = c s^n exp(-s/sigma0) (eq. fdist; n the only free parameter)."""
    g = res[f"pdf/{component}"]
    x = _centres(g["edges"][()])
    dens = g["density"][()]
    m = dens > 0
    ax.semilogy(x[m], dens[m], marker, ms=3, color=color,
                mfc=color if filled else "white", label=label)
    P.data.put(f"{key}/{component}/x", x, "1")
    P.data.put(f"{key}/{component}/density", dens, "1")
    s = res["summary"].attrs
    mean = float(s["mean_sigma_n" if component == "normal" else "mean_sigma_t"])
    if fit and component == "normal" and f"nfit/{fit}" in res:
        f = res[f"nfit/{fit}"]
        n, sig0, nz = float(f.attrs["n"]), float(f.attrs["sigma0"]), float(f.attrs["mean_nz"])
        xs = np.linspace(max(x[0], 1e-3), x[-1], 300)
        model = nfit_density(xs, n, sig0)
        ax.semilogy(xs, model, "-", lw=1, color=color)
        P.data.put(f"{key}/fit_{fit}/x", xs, "1")
        P.data.put(f"{key}/fit_{fit}/density", model, "1", n=n, n_error=float(f.attrs["n_error"]),
                   sigma0=sig0, mean_nz=nz)
        if annotate:
            note(ax, f"n = {n:.2f}±{float(f.attrs['n_error']):.2f}\n$\\sigma_0$ = {num(sig0)}\n"
                 r"$\langle\tilde\sigma\rangle_{nz}$" + f" = {num(nz)}"
                 + (f"\n{mean_symbol(component)} = {num(mean)}" if annotate == "mean" else ""),
                 loc=(0.97, 0.97), ha="right")
    if xlabel:
        sym = "n" if component == "normal" else "t"
        ax.set_xlabel(rf"$\tilde\sigma_{sym} = \sigma_{sym}/\langle\sigma_{sym}\rangle$")
    ax.set_ylabel(r"$P_{nz}(\tilde\sigma)$")
    if m.any():
        # the range of every PDF drawn on this panel so far (the last one's alone hid the others'
        # tails below the axis while the x range still ran out to them)
        lo = min(float(dens[m].min()), getattr(ax, "_pdf_lo", math.inf))
        hi = max(float(dens[m].max()), getattr(ax, "_pdf_hi", 0.0))
        ax._pdf_lo, ax._pdf_hi = lo, hi
        ax.set_ylim(lo / 3, hi * 3)
    return mean


def num(x, digits=3):
    """A number with `digits` significant digits, without an exponent from 0.001 to 10^6."""
    x = float(x)
    if not math.isfinite(x) or x == 0 or not 1e-3 <= abs(x) < 1e6:
        return f"{x:.{digits}g}"
    return f"{x:.{max(0, digits - 1 - math.floor(math.log10(abs(x))))}f}"


def mean_symbol(component="normal"):
    return r"$\langle\sigma_n\rangle$" if component == "normal" else r"$\langle\sigma_t\rangle$"


def nfit_density(x, n, sigma0):
    """c x^n exp(-x/sigma0), c = 1/(Gamma(n+1) sigma0^(n+1)) (eq. c1)."""
    logc = -math.lgamma(n + 1) - (n + 1) * math.log(sigma0)
    return np.exp(logc + n * np.log(x) - x / sigma0)


def slope_guide(ax, x0, x1, y0, slope, text=None, side="above", **kw):
    """A straight line of the given log-log slope from (x0, y0) to x1, labelled on the given side
    at the end where the label clears it (above a falling line: its upper, left end; below it:
    its lower, right end), so that a guide drawn within the panel's data keeps its label inside."""
    xs = np.array([x0, x1])
    ax.loglog(xs, y0 * (xs / x0) ** slope, "k-", lw=0.7, **kw)
    left = (side == "above") == (slope < 0)
    xa = x0 if left else x1
    ax.annotate(text or f"slope {slope:g}".replace("-", "\N{MINUS SIGN}"), (xa, y0 * (xa / x0) ** slope),
                xytext=(0, 3 if side == "above" else -3), textcoords="offset points",
                ha="left" if left else "right", va="bottom" if side == "above" else "top")


def sweep_ticks(axis, values):
    """Ticks of a log axis at the sweep's points, labelled as plain numbers (5, 10, 20 rather
    than 5x10^0, 10^1, 2x10^1 over a decade or two)."""
    v = np.unique(np.asarray(values, float)[np.isfinite(values)])
    axis.set_major_locator(matplotlib.ticker.FixedLocator(v))
    axis.set_major_formatter(matplotlib.ticker.FixedFormatter([registry.fmt(x) for x in v]))
    axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def note(ax, text, loc=(0.03, 0.97), **kw):
    kw = {"ha": "left", "va": "top", **kw}
    ax.text(*loc, text, transform=ax.transAxes, **kw)


def fit_failed(P: Plot, ax, name, loc=(0.03, 0.97), va="top"):
    """The note of a failed fit: why it failed, wrapped to the panel's width."""
    import textwrap
    width_in = ax.get_position().width * ax.figure.get_size_inches()[0]
    chars = max(20, int(width_in * 72 / (0.6 * MIN_PT)) - 2)
    note(ax, textwrap.fill("fit failed: " + P.fit_error(name), chars, max_lines=4, placeholder=" ..."),
         loc=loc, va=va)


def sweep_panels(P: Plot, axes, entries, stress_analysis="stress-bottom-wall-dt0.04Tw"):
    """Panels (b)-(d) of the shear-rate sweeps (cv, bagnold01) on the three axes given: velocity
    profiles, bottom-wall stress PDFs and scaled energies, one colour per run; returns the
    handles of a legend naming each run's colour and the energies' two lines."""
    from matplotlib.lines import Line2D
    b, c, d = axes
    handles = []
    for i, e in enumerate(entries):
        col = COLORS[i % len(COLORS)]
        profile_panel(P, b, e, density=False, transients=False, key=f"b/{e.key}",
                      style={"color": col, "label": e.legend})
        pdf_panel(P, c, P.result(e.scene, stress_analysis), f"c/{e.key}",
                  fit=None, color=col, marker="o-", label=e.legend, xlabel=False)
        energy_panel(P, d, e, key=f"d/{e.key}", color=col, label=e.legend, steady=False)
        handles.append(Line2D([], [], color=col, marker="o", lw=1, label=e.legend))
    b.set_title("(b) velocity profiles", loc="left")
    c.set_xlabel(r"$\tilde\sigma_n = \sigma_n/\langle\sigma_n\rangle$")
    c.set_title("(c) bottom-wall stress PDF", loc="left")
    d.set_title("(d) scaled energy", loc="left")
    return handles + [Line2D([], [], lw=0.6, color="0.6", label="(d) raw: light"),
                      Line2D([], [], lw=1.0, color="0.2", label="(d) smoothed: dark")]
