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
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import registry  # noqa: E402

sys.path.insert(0, os.path.join(registry.ROOT, "python"))
import shearcell  # noqa: E402

STRESS_UNIT = r"$\rho_s\langle d\rangle^2/\mathrm{s}^2$"
PANEL_LETTERS = "abcdefghijklmnop"
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]

plt.rcParams.update({"font.size": 8, "axes.titlesize": 8, "legend.fontsize": 6.5,
                     "axes.labelsize": 8, "figure.dpi": 110, "savefig.dpi": 130})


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

    def figure(self, nrows, ncols, w=2.1, h=1.9, title=None, **kw):
        fig, axes = plt.subplots(nrows, ncols, figsize=(w * ncols + 0.4, h * nrows + 0.6),
                                 squeeze=False, **kw)
        fig.suptitle(title or f"{self.label} ({self.R.scale} scale)", fontsize=9)
        return fig, axes

    def save(self, fig):
        os.makedirs(os.path.dirname(os.path.abspath(self.out)), exist_ok=True)
        fig.tight_layout()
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
# Profiles

def _bins(edges):
    return np.arange(1, len(edges))


def _from_zero(ax, axis, values):
    """Start the x or y range at 0 and keep it wide enough for everything drawn so far: set_xlim /
    set_ylim with one end given freeze the other at the first curve's, which clipped the curves of
    a panel drawn after it."""
    top = 1.05 * float(np.nanmax(np.append(np.asarray(values, float), 0.0)))
    if axis == "x":
        ax.set_xlim(0, max(ax.get_xlim()[1], top))
    else:
        ax.set_ylim(0, max(ax.get_ylim()[1], top))


def profile_panel(P: Plot, ax, entry, analysis="profiles", field="y", transients=True,
                  key=None, velocity=True, density=True, style=None):
    """Steady v_theta/(Omega_top rho) (triangles) and nu (circles) vs bin number, transient
    profiles (every twelfth of the run) as a shadow of dashed lines. field: 'y' or 'r'."""
    res = P.result(entry.scene, analysis)
    key = key or f"{entry.key}/{analysis}"
    edges = res[f"profiles/{field}_edges"][()]
    n = _bins(edges)
    st = res["profiles/steady"]
    style = style or {}
    c = style.get("color", "k")
    qty, drawn = [], []
    if velocity:
        qty.append(("vtheta_scaled", "^", "-", r"$v_\theta/(\Omega_{top}\rho)$"))
    if density:
        qty.append(("nu", "o", "--", r"$\nu$"))
    for name, marker, ls, lab in qty:
        if transients:
            tr = res[f"profiles/transient/{field}_{name}"][()]
            for row in tr:
                if np.all(np.isfinite(row)):
                    ax.plot(row, n, ls=":", lw=0.6, color="0.6")
            P.data.put(f"{key}/transient_{field}_{name}", tr, "1")
        v = st[f"{field}_{name}"][()]
        drawn.append(v)
        ax.plot(v, n, marker=marker, ls=ls, ms=3.5, color=c, lw=1,
                mfc=c if name != "nu" else "white", label=style.get("label", lab))
        P.data.put(f"{key}/{field}_{name}", v, "1")
    P.data.put(f"{key}/{field}_bin", n, "count")
    P.data.put(f"{key}/{field}_edges", edges, "<d>")
    ax.set_ylabel(f"{field} bin number")
    ax.set_xlabel(r"$v_\theta/(\Omega_{top}\rho)$, $\nu$" if velocity and density else
                  (r"$v_\theta/(\Omega_{top}\rho)$" if velocity else r"$\nu$"))
    _from_zero(ax, "x", np.concatenate(drawn) if drawn else [])
    ax.set_yticks(n[:: max(1, len(n) // 5)])
    return st


def diameter_panel(P: Plot, ax, entry, analysis="profiles"):
    res = P.result(entry.scene, analysis)
    edges = res["profiles/y_edges"][()]
    n = _bins(edges)
    tr = res["profiles/transient/y_d"][()]
    for row in tr:
        if np.all(np.isfinite(row)):
            ax.plot(row, n, ls=":", lw=0.6, color="0.6")
    d = res["profiles/steady/y_d"][()]
    ax.plot(d, n, "s-", ms=3, color="k", lw=1)
    P.data.put(f"{entry.key}/y_d", d, "<d>")
    P.data.put(f"{entry.key}/transient_y_d", tr, "<d>")
    ax.set_xlabel(r"mean diameter $\langle d\rangle_{bin}$ [$\langle d\rangle$]")
    ax.set_ylabel("y bin number")
    ax.set_xlim(0.9, 1.1)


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
    ax.set_ylabel("scaled energy")
    _from_zero(ax, "y", e)
    if inset:
        # the last ~5 oscillation periods: the modulation by the oscillating bottom wall
        run = P.run(entry.scene)
        Tw = run.wall_period
        ins = ax.inset_axes([0.55, 0.12, 0.42, 0.35])
        series = run.series(["t", "ke_trans", "ke_rot"])
        rt = series["t"]
        ke = series["ke_trans"] + series["ke_rot"]
        mm = rt >= rt[-1] - 5 * Tw
        ins.plot(rt[mm], ke[mm], lw=0.6, color=c)
        ins.tick_params(labelsize=5)
        ins.set_title("KE, last 5 $T_w$", fontsize=5)
        P.data.put(f"{key}/inset_t", rt[mm], "s")
        P.data.put(f"{key}/inset_kinetic_energy", ke[mm], "rho_s <d>^5/s^2")
    return a


# --------------------------------------------------------------------------------------------
# Stress PDFs and n-fits

def _centres(edges):
    return 0.5 * (edges[1:] + edges[:-1])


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
            ax.text(0.97, 0.96, f"n = {n:.2f}±{float(f.attrs['n_error']):.2f}\n"
                    f"$\\sigma_0$ = {sig0:.3g}\n"
                    r"$\langle\tilde\sigma\rangle_{nz}$" + f" = {nz:.3g}",
                    transform=ax.transAxes, ha="right", va="top", fontsize=6)
    if xlabel:
        sym = "n" if component == "normal" else "t"
        ax.set_xlabel(rf"$\sigma_{sym}/\langle\sigma_{sym}\rangle$, "
                      rf"$\langle\sigma_{sym}\rangle$ = {mean:.3g} " + STRESS_UNIT)
    ax.set_ylabel(r"$P_{nz}(\tilde\sigma)$")
    if m.any():
        # the range of every PDF drawn on this panel so far (the last one's alone hid the others'
        # tails below the axis while the x range still ran out to them)
        lo = min(float(dens[m].min()), getattr(ax, "_pdf_lo", math.inf))
        hi = max(float(dens[m].max()), getattr(ax, "_pdf_hi", 0.0))
        ax._pdf_lo, ax._pdf_hi = lo, hi
        ax.set_ylim(lo / 3, hi * 3)
    return mean


def nfit_density(x, n, sigma0):
    """c x^n exp(-x/sigma0), c = 1/(Gamma(n+1) sigma0^(n+1)) (eq. c1)."""
    logc = -math.lgamma(n + 1) - (n + 1) * math.log(sigma0)
    return np.exp(logc + n * np.log(x) - x / sigma0)


def slope_guide(ax, x0, x1, y0, slope, text=None, **kw):
    """A straight line of the given log-log slope from (x0, y0) to x1."""
    xs = np.array([x0, x1])
    ax.loglog(xs, y0 * (xs / x0) ** slope, "k-", lw=0.8, **kw)
    ax.text(x1, y0 * (x1 / x0) ** slope, text or f"slope {slope:g}", fontsize=6,
            ha="left", va="center")


def note(ax, text, loc=(0.03, 0.97), **kw):
    ax.text(*loc, text, transform=ax.transAxes, ha="left", va="top", fontsize=6, **kw)


def fit_text(P: Plot, name, fmt_fn):
    f = P.fit(name)
    return fmt_fn(f) if f is not None else "fit failed: " + P.fit_error(name)[:60]


def sweep_panels(P: Plot, ax, entries, stress_analysis="stress-bottom-wall-dt0.04Tw"):
    """Panels (b)-(d) of the shear-rate sweeps (cv, bagnold01): velocity profiles, bottom-wall
    stress PDFs and scaled energies, one colour per run."""
    for i, e in enumerate(entries):
        c = COLORS[i % len(COLORS)]
        profile_panel(P, ax[0, 1], e, density=False, transients=False, key=f"b/{e.key}",
                      style={"color": c, "label": e.legend})
        pdf_panel(P, ax[0, 2], P.result(e.scene, stress_analysis), f"c/{e.key}",
                  fit=None, color=c, marker="o-", label=e.legend, xlabel=False)
        energy_panel(P, ax[0, 3], e, key=f"d/{e.key}", color=c, label=e.legend, steady=False)
    ax[0, 1].legend(loc="lower right")
    ax[0, 1].set_title("(b) velocity profiles", loc="left")
    ax[0, 2].set_xlabel(r"$\sigma_n/\langle\sigma_n\rangle$")
    ax[0, 2].set_title("(c) bottom-wall stress PDF", loc="left")
    ax[0, 3].set_title("(d) scaled energy", loc="left")
