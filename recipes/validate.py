#!/usr/bin/python3
"""The paper's numbers against the results of one scale (docs/validation.md).

    /usr/bin/python3 recipes/validate.py --scale quick [--results results] [--bindir DIR] --out results/quick/validation.md

Reads what the workflow made (figure HDF5 files, the analyses' JSON summaries, the fits across
runs) and writes one Markdown table (and the same rows as JSON beside it, OUT.json): for every
number or trend the paper states in its text, where it says it, the criterion applied, our value
and whether it agrees. Run it after `snakemake ... --config scale=S` (the Snakefile's
`results/S/validation.md` target does both). It never fails because a value disagrees: the
report says so. A value that could not be computed (a missing or damaged file, a failed fit) is
"n/a" with the reason, for that row only. Exit status 2, with one line, for bad arguments; 4 when
the table cannot be written (nothing half-written is left).

The paper gives most of its numbers without errors; each criterion below says what is accepted
and why. At the smoke scale the runs last a fraction of a second and the rows are meaningless
(the test suite runs the script there only to check that every row is produced).
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import registry  # noqa: E402

sys.path.insert(0, os.path.join(registry.ROOT, "python"))
from shearcell import RunFileError, load_result, open_run  # noqa: E402


class Missing(Exception):
    """A value that cannot be computed from the results at hand (file missing, fit failed)."""


class Checks:
    def __init__(self, R: registry.Registry):
        self.R = R
        self.rows = []

    # -- inputs
    def entry(self, label, key, group="runs"):
        for e in self.R.figures[label].groups[group]:
            if e.key == key:
                return e
        raise Missing(f"{label}: no entry {key!r} in group {group!r} at this scale")

    def summary(self, label, key, name, group="runs"):
        path = self.R.analysis_file(self.entry(label, key, group).scene, name) + ".json"
        return self._json(path)

    def fit(self, name):
        """The fit's summary; Missing with the fit's own reason when it failed (the result file's
        `failed` attribute, as the figures read it, plotlib.Plot.fit)."""
        path = self.R.fit_file(name)
        if not os.path.exists(path):
            raise Missing(f"{path} is missing")
        failed = load_result(path).failed
        if failed is not None:
            raise Missing(f"fit {name} failed: {failed}")
        return self._json(path + ".json")

    # -- batch means over the steady window's blocks (registry.blocked)
    def _block_files(self, label, key, name, group):
        scene = self.entry(label, key, group).scene
        return [self.R.analysis_file(scene, f"{name}-block{b}") for b in range(1, registry.Registry.BLOCKS + 1)]

    def blocks(self, label, key, name, group="runs"):
        """The results of analysis `name` over each block: Missing unless all are there."""
        out = []
        for path in self._block_files(label, key, name, group):
            if not os.path.exists(path):
                raise Missing(f"{path} is missing")
            out.append(load_result(path))
        return out

    def block_summaries(self, label, key, name, group="runs"):
        """The JSON summaries of analysis `name` over each block."""
        return [self._json(path + ".json") for path in self._block_files(label, key, name, group)]

    def block_sem(self, label, key, name, of):
        """The batch-means error of of(result) over the blocks of analysis `name`."""
        return sem([of(b) for b in self.blocks(label, key, name)])

    @staticmethod
    def _json(path):
        if not os.path.exists(path):
            raise Missing(f"{path} is missing")
        try:
            with open(path) as f:
                return json.load(f)
        except ValueError as e:
            raise ValueError(f"{path}: not JSON ({e})") from e

    def figure(self, label):
        path = self.R.figure_prefix(label) + ".h5"
        if not os.path.exists(path):
            raise Missing(f"{path} is missing")
        try:
            return h5py.File(path, "r")
        except OSError as e:
            raise OSError(f"{path}: {e}") from e

    def value(self, d, key):
        v = d.get(key)
        if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise Missing(f"no finite {key!r} in the summary")
        return float(v)

    # -- one row
    def check(self, cid, figure, what, paper, source, criterion):
        """Decorator: the function returns (ours: str, verdict): verdict True (agrees), False
        (differs), None (a value only reported) or "inconclusive" (ours too uncertain to decide)."""
        def deco(fn):
            try:
                ours, ok = fn()
                status = ("reported" if ok is None else ok if isinstance(ok, str)
                          else "agrees" if ok else "differs")
            except Missing as e:
                ours, status = f"n/a: {e}", "n/a"
            except KeyError as e:  # a dataset or attribute the figure does not hold (h5py's message)
                ours, status = f"n/a: not in the results: {e}", "n/a"
            except (OSError, ValueError, RunFileError) as e:  # a damaged HDF5 or JSON file: this row only
                ours, status = f"n/a: cannot read the results: {e}", "n/a"
            self.rows.append(dict(id=cid, figure=figure, what=what, paper=paper, source=source,
                                  criterion=criterion, ours=ours, status=status))
            return fn
        return deco


def slope(x, y):
    """Least-squares slope of ln y on ln x."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if m.sum() < 3:
        raise Missing(f"{m.sum()} points for a slope; need 3")
    return float(np.polyfit(np.log(x[m]), np.log(y[m]), 1)[0])


def bins(v, what, only=None):
    """A profile's bins (or bin `only`, 0 the lowest) for a criterion that reads them: Missing
    when one is undefined (NaN in the analysis result: the bin held no particle in the steady
    window, so it has no velocity or mean diameter), not a comparison that is silently false."""
    v = np.asarray(v, float)
    pick = v if only is None else v[only:only + 1]
    empty = [int(k) + 1 + (only or 0) for k in np.flatnonzero(~np.isfinite(pick))]
    if empty:
        raise Missing(f"{what}: bin {', '.join(map(str, empty))} held no particle (no mean)")
    return pick if only is None else float(pick[0])


def fmt(x, digits=3):
    return f"{x:.{digits}g}"


def sem(values):
    """Standard error of the mean of one number computed in each block (batch means): the
    sample standard deviation over the blocks / sqrt(blocks); NaN with fewer than two finite."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1) / math.sqrt(len(v))) if len(v) >= 2 else math.nan


def pm(x, err, digits=2, scale=1.0):
    """x ± err (err as batch means give it; no error shown when it is NaN)."""
    if not math.isfinite(err):
        return f"{scale * x:.{digits}f}"
    return f"{scale * x:.{digits}f} ± {scale * err:.{digits}f}"


def build(C: Checks):
    # ---------------------------------------------------------------- gb: the typical cell
    t_paper = {"a": 15.0, "b": 15.0, "c": 2.0, "d": 6.0}

    @C.check("gb-teq", "gb", "equilibrating times t_eq of the four typical cells (a)–(d)",
             "15, 15, 2, 6 s", "Sec. III A, after Fig. gb",
             "each within a factor 2 of the paper's (its t_eq are read off the energy plots)")
    def _():
        t = {k: C.value(C.summary("gb", k, "energy"), "t_e") for k in "abcd"}
        ok = all(0.5 <= t[k] / t_paper[k] <= 2.0 for k in "abcd")
        return ", ".join(fmt(t[k], 2) for k in "abcd") + " s", ok

    @C.check("gb-numax", "gb", "largest local volume fraction, at intermediate heights",
             "≈ 58 % for each of the four cells (\"all particles are binned\")", "Sec. III A",
             "each 0.54–0.62 and not in the first or last y bin, counting each sphere in its centre's "
             "bin as the paper does; exact volumes reported beside")
    def _():
        with C.figure("gb") as f:
            centre = {k: f[f"{k}/profiles_centre/y_nu"][()] for k in "abcd"}
            exact = {k: f[f"{k}/profiles/y_nu"][()] for k in "abcd"}
        ok = all(0.54 <= np.nanmax(nu) <= 0.62 and 0 < int(np.nanargmax(nu)) < len(nu) - 1 for nu in centre.values())

        def show(nus, name):  # each maximum ± the batch-means error of its bin's nu
            out = []
            for k, nu in nus.items():
                i = int(np.nanargmax(nu))
                err = C.block_sem("gb", k, name, lambda b: b["profiles/steady/y_nu"][i])
                out.append(f"{pm(np.nanmax(nu), err, 1, 100)} % (bin {i + 1})")
            return ", ".join(out)
        return f"centres: {show(centre, 'profiles-centre')}; exact volumes: {show(exact, 'profiles')}", ok

    @C.check("gb-segregation", "gb", "size segregation over an oscillating bottom: small particles in the first two bins",
             "bins 1–2 of (c), (d) mostly small particles", "Sec. III A, Fig. gb third row",
             "mean diameter of bins 1–2 below that of bins 3–10 in (c) and (d), not below by as much in (a), (b)")
    def _():
        with C.figure("gb") as f:
            dd = {k: f[f"{k}/y_d"][()] for k in "abcd"}
        gap_of = lambda d: float(np.nanmean(d[2:]) - np.nanmean(d[:2]))
        gap = {k: gap_of(d) for k, d in dd.items()}
        ok = gap["c"] > 0 and gap["d"] > 0 and min(gap["c"], gap["d"]) > max(gap["a"], gap["b"])
        err = {k: C.block_sem("gb", k, "profiles", lambda b: gap_of(b["profiles/steady/y_d"])) for k in "abcd"}
        return "⟨d⟩(3–10) − ⟨d⟩(1–2): " + ", ".join(f"{k} {pm(gap[k], err[k], 3)}" for k in "abcd") + " ⟨d⟩", ok

    # ---------------------------------------------------------------- forces_1: stresses on the walls
    def top_bottom(label, k, key):
        """One summary value of the top and of the bottom wall's stresses (sensors of 1.09², Δt = T_w/10)."""
        return tuple(C.value(C.summary(label, k, f"stress-{wall}-square1.09-dt0.1Tw"), key) for wall in ("top", "bottom"))

    def block_err(label, k, key, of):
        """Batch-means error of of(top, bottom) over the blocks of the steady window."""
        tops, bots = ([C.value(b, key) for b in C.block_summaries(label, k, f"stress-{wall}-square1.09-dt0.1Tw")]
                      for wall in ("top", "bottom"))
        return sem([of(t, b) for t, b in zip(tops, bots)])

    @C.check("forces1-balance", "forces_1", "mean normal stress on the top and the bottom wall",
             "equal within the statistical error", "Sec. IV A, after eq. (fnz)",
             "|⟨σ⟩_top − ⟨σ⟩_bottom| ≤ 10 % of their mean in each of (a)–(d) (no errors are given)")
    def _():
        out, ok = [], True
        rel_of = lambda top, bot: abs(top - bot) / (0.5 * (top + bot))
        for k in "abcd":
            top, bot = top_bottom("forces_1", k, "mean_sigma_n")
            rel = rel_of(top, bot)
            ok &= rel <= 0.10
            out.append(f"{k} {fmt(top)}/{fmt(bot)} (differ by {pm(rel, block_err('forces_1', k, 'mean_sigma_n', rel_of), 1, 100)} %)")
        return "top/bottom " + ", ".join(out) + " ρ_s⟨d⟩²/s²", ok

    @C.check("forces1-widths", "forces_1", "which wall's stress distribution is wider",
             "the top's without oscillations (a, b), the bottom's with them (c, d)", "Sec. IV A",
             "sign of width_top − width_bottom in each of (a)–(d)")
    def _():
        out, ok = [], True
        for k in "abcd":
            wt, wb = top_bottom("forces_1", k, "width")
            ok &= (wt > wb) if k in "ab" else (wb > wt)
            out.append(f"{k} {fmt(wt)}/{fmt(wb)} (top − bottom {pm(wt - wb, block_err('forces_1', k, 'width', lambda t, b: t - b), 3)})")
        return "top/bottom " + ", ".join(out), ok

    @C.check("gb-glued", "gb", "glued particles on the top wall and the shear through the cell (fixed bottom)",
             "(a) glued: significant shear throughout; (b) no glued: no significant shear although the wall "
             "is very frictional", "Sec. III A",
             "mean scaled v_θ over bins 1–9 at least twice as large in (a) as in (b), and ≤ 0.15 in (b)")
    def _():
        with C.figure("gb") as f:
            va, vb = (float(np.nanmean(f[f"{k}/profiles/y_vtheta_scaled"][()][:9])) for k in "ab")
        ea, eb = (C.block_sem("gb", k, "profiles", lambda b: np.nanmean(b["profiles/steady/y_vtheta_scaled"][:9]))
                  for k in "ab")
        return f"(a) {pm(va, ea)}, (b) {pm(vb, eb)}", va >= 2 * vb and vb <= 0.15

    @C.check("gb-oscillation", "gb", "the three effects of the bottom's oscillation",
             "1) more slip at the bottom, 2) the dense cluster further from the bottom, 3) shorter equilibrating "
             "times", "Conclusions; Sec. III A",
             "(c) against (a) and (d) against (b): scaled v_θ of bin 1 larger, the densest bin higher or equal, t_e shorter")
    def _():
        with C.figure("gb") as f:
            v1 = {k: bins(f[f"{k}/profiles/y_vtheta_scaled"][()], f"gb ({k}) velocity", 0) for k in "abcd"}
            top = {k: int(np.nanargmax(f[f"{k}/profiles/y_nu"][()])) + 1 for k in "abcd"}
        te = {k: C.value(C.summary("gb", k, "energy"), "t_e") for k in "abcd"}
        ok = all(v1[o] > v1[n] and top[o] >= top[n] and te[o] < te[n] for o, n in (("c", "a"), ("d", "b")))
        e1 = {k: C.block_sem("gb", k, "profiles", lambda b: b["profiles/steady/y_vtheta_scaled"][0]) for k in "abcd"}
        return ("bin-1 v " + "/".join(pm(v1[k], e1[k]) for k in "abcd") + "; densest bin " +
                "/".join(str(top[k]) for k in "abcd") + "; t_e " + "/".join(fmt(te[k], 2) for k in "abcd") +
                " s (a/b/c/d)"), ok

    # ---------------------------------------------------------------- forces_2: tangential stresses
    @C.check("forces2-sign", "forces_2", "sign of the mean tangential stress",
             "positive on the top wall (it drives), negative on the bottom (it brakes)", "Sec. IV B",
             "in each of (a)–(d)")
    def _():
        t = {k: top_bottom("forces_2", k, "mean_sigma_t") for k in "abcd"}
        ok = all(a > 0 > b for a, b in t.values())
        e = {k: (block_err("forces_2", k, "mean_sigma_t", lambda t, b: t), block_err("forces_2", k, "mean_sigma_t", lambda t, b: b))
             for k in "abcd"}
        return "top/bottom " + ", ".join(f"{k} {pm(a, e[k][0])}/{pm(b, e[k][1])}" for k, (a, b) in t.items()), ok

    @C.check("forces2-ratio", "forces_2", "|⟨σ_t⟩| on the top wall against the bottom wall",
             "≈ 3 without oscillations (a, b), ≈ 5 with them (c, d)", "Sec. IV B",
             "(a), (b) between 2 and 4.5; (c), (d) between 3.3 and 7.5 (a factor 1.5 about the paper's), "
             "and larger with oscillations")
    def _():
        r = {k: abs(a / b) for k, (a, b) in ((k, top_bottom("forces_2", k, "mean_sigma_t")) for k in "abcd")}
        ok = all(2 <= r[k] <= 4.5 for k in "ab") and all(3.3 <= r[k] <= 7.5 for k in "cd") and \
            min(r["c"], r["d"]) > max(r["a"], r["b"])
        e = {k: block_err("forces_2", k, "mean_sigma_t", lambda t, b: abs(t / b)) for k in "abcd"}
        return ", ".join(f"{k} {pm(r[k], e[k], 1)}" for k in "abcd"), ok

    @C.check("forces2-glued", "forces_2", "|⟨σ_t⟩| on the top wall with and without glued particles",
             "considerably larger with glued particles", "Sec. IV B",
             "(a) > (b) and (c) > (d) on the top wall")
    def _():
        t = {k: abs(top_bottom("forces_2", k, "mean_sigma_t")[0]) for k in "abcd"}
        e = {k: block_err("forces_2", k, "mean_sigma_t", lambda t, b: abs(t)) for k in "abcd"}
        return ", ".join(f"{k} {pm(t[k], e[k], 1)}" for k in "abcd"), t["a"] > t["b"] and t["c"] > t["d"]

    @C.check("forces2-width", "forces_2", "tangential against normal stress PDF on the bottom wall, oscillating bottom",
             "noticeably wider tangential distributions in (c), (d)", "Sec. IV B",
             "width of σ̃_t above that of σ̃_n on the bottom wall in (c) and (d)")
    def _():
        w = {k: C.summary("forces_2", k, "stress-bottom-square1.09-dt0.1Tw") for k in "cd"}
        wt, wn = {k: C.value(w[k], "width_t") for k in w}, {k: C.value(w[k], "width") for k in w}
        blocks = {k: C.block_summaries("forces_2", k, "stress-bottom-square1.09-dt0.1Tw") for k in "cd"}
        e = {k: sem([C.value(b, "width_t") - C.value(b, "width") for b in blocks[k]]) for k in "cd"}
        return (", ".join(f"{k} {fmt(wt[k])} vs {fmt(wn[k])} (difference {pm(wt[k] - wn[k], e[k])})" for k in "cd"),
                all(wt[k] > wn[k] for k in "cd"))

    # ---------------------------------------------------------------- time_sig: correlations
    def same_lags(k, lag):
        """time_sig's blocks of run k whose correlations span the same lags as the whole window's
        (shorter runs' blocks hold fewer: no error then)."""
        return [b for b in C.blocks("time_sig", k, "corr-bottom") if np.array_equal(b["corr/lag"], lag)]

    @C.check("timesig-cross", "time_sig", "cross- against auto-correlation of the bottom-wall stresses",
             "⟨σ̃_n σ̃_t⟩ = ⟨σ̃_n σ̃_n⟩ to within small error (eq. corr with K = 1)", "Sec. IV B, Fig. time_sig",
             "median over the lags of |C_nt − C_nn|/C_nn ≤ 0.1 in each of (a)–(d)")
    def _():
        def median_gap(nt, nn):
            with np.errstate(divide="ignore", invalid="ignore"):
                return float(np.nanmedian(np.abs(nt - nn) / nn))
        with C.figure("time_sig") as f:
            d = {k: median_gap(f[f"{k}/corr/nt"][()], f[f"{k}/corr/nn"][()]) for k in "abcd"}
            lags = {k: f[f"{k}/corr/lag"][()] for k in "abcd"}
        e = {k: sem([median_gap(b["corr/nt"], b["corr/nn"]) for b in same_lags(k, lags[k])]) for k in "abcd"}
        return ", ".join(f"{k} {pm(d[k], e[k], 3)}" for k in "abcd"), all(v <= 0.1 for v in d.values())

    @C.check("timesig-decay", "time_sig", "the correlations at long lags without oscillations",
             "decrease to the uncorrelated value 1 in (a), (b); faster in (a) (larger velocities)", "Sec. IV B",
             "C_nn at the longest lag within 0.15 of 1 in (a) and (b), and the lag where C_nn − 1 falls to half "
             "its value at lag 0 (linear interpolation) shorter in (a) than in (b)")
    def _():
        def half_decay(lag, nn, k):
            x = (nn - 1) / (nn[0] - 1)
            j = int(np.argmax(x < 0.5))
            if not (x < 0.5).any() or j == 0:
                raise Missing(f"({k}): C_nn − 1 never falls to half its lag-0 value")
            return float(lag[j - 1] + (0.5 - x[j - 1]) / (x[j] - x[j - 1]) * (lag[j] - lag[j - 1]))
        end, tau, e_end, e_tau = {}, {}, {}, {}
        with C.figure("time_sig") as f:
            for k in "ab":
                lag, nn = f[f"{k}/corr/lag"][()], f[f"{k}/corr/nn"][()]
                end[k], tau[k] = float(nn[-1]), half_decay(lag, nn, k)
                blocks = same_lags(k, lag)
                e_end[k] = sem([b["corr/nn"][-1] for b in blocks])
                taus = []
                for b in blocks:
                    try:
                        taus.append(half_decay(lag, b["corr/nn"], k))
                    except Missing:  # a block that never decays to half: no term of the error
                        pass
                e_tau[k] = sem(taus)
        ok = all(abs(v - 1) <= 0.15 for v in end.values()) and tau["a"] < tau["b"]
        return (", ".join(f"{k} C_nn(end) {pm(end[k], e_end[k])}, half-decay {pm(1e3 * tau[k], 1e3 * e_tau[k], 2)} ms"
                          for k in "ab")), ok

    # ---------------------------------------------------------------- elastic side walls (bnosh*)
    @C.check("bnosh1-shape", "bnosh1", "velocity profile with elastic, smooth side walls (V = 10 rad/s)",
             "linear-asymmetric: almost linear, very large slip at the bottom, almost none at the top",
             "Sec. III C, Fig. bnosh1",
             "scaled v_θ increasing from bin to bin (within 0.05), top bin ≥ 0.8, bottom bin ≥ 0.2")
    def _():
        keys = [e.key for e in C.R.figures["bnosh1"].groups["runs"]]
        key = "V=10" if "V=10" in keys else keys[len(keys) // 2]
        with C.figure("bnosh1") as f:
            v = f[f"{key}/profiles/y_vtheta_scaled"][()]
        d = bins(v, f"bnosh1 {key} velocity")
        ok = bool(np.all(np.diff(d) > -0.05)) and d[-1] >= 0.8 and d[0] >= 0.2
        return f"{key}: " + " ".join(f"{x:.2f}" for x in v), ok

    @C.check("bnosh1-profiles", "bnosh1", "scaled velocity profiles with elastic, smooth side walls at different V",
             "almost identical for V = 0.1–35 rad/s", "Sec. III C, after Fig. bnosh3",
             "largest difference between the runs' scaled profiles ≤ 0.1 in every bin")
    def _():
        with C.figure("bnosh1") as f:
            keys = [e.key for e in C.R.figures["bnosh1"].groups["runs"]]
            prof = np.array([f[f"{k}/profiles/y_vtheta_scaled"][()] for k in keys])
        d = float(np.nanmax(prof.max(axis=0) - prof.min(axis=0)))
        return f"{fmt(d, 2)} over {', '.join(keys)}", d <= 0.1

    @C.check("bnosh3-te", "bnosh3", "equilibrating time against the shearing velocity",
             "t_e ∝ 1/V (equal strain to the steady state)", "Sec. III C, Fig. bnosh3",
             "power-law exponent −1 within 0.15 or two standard errors")
    def _():
        d = C.fit("bnosh3-te")
        b, e = C.value(d, "power_b"), C.value(d, "power_b_error")
        return f"t_e ∝ V^({b:.2f} ± {e:.2f}) over {d['runs'] - d.get('excluded', 0)} runs", abs(b + 1) <= max(0.15, 2 * e)

    @C.check("bnosh3-dte", "bnosh3", "equilibrating time at V = 10 rad/s, μ_w = 0.9",
             "δt_e = 18 ± 4 s", "Sec. III C, after Fig. bnosh5 (“consistent with … Fig. bnosh3”)",
             "a/V at V = 10 from the fit t_e = a/V within 18 ± 4 s (the paper's error) plus ours")
    def _():
        d = C.fit("bnosh3-te")
        a, e = C.value(d, "a"), C.value(d, "a_error")
        return f"a/10 = {a / 10:.1f} ± {e / 10:.1f} s (a = {fmt(a)} rad)", abs(a / 10 - 18) <= 4 + e / 10

    @C.check("bnosh4-muc", "bnosh4", "critical top-wall friction of the delayed dynamics",
             "t_c = a/(μ_w − μ_c)², a = 1.07 s, μ_c = 0.33", "Sec. III C, Fig. bnosh4 (d)",
             "μ_c within 0.1 or two standard errors of 0.33; inconclusive if its standard error exceeds 0.1")
    def _():
        d = C.fit("bnosh4-transition")
        mc, e = C.value(d, "mu_c"), C.value(d, "mu_c_error")
        a, ae = C.value(d, "a"), C.value(d, "a_error")
        ours = f"μ_c = {mc:.2f} ± {e:.2f}, a = {a:.2f} ± {ae:.2f} s"
        if e > 0.1:
            return ours, "inconclusive"
        return ours, abs(mc - 0.33) <= max(0.1, 2 * e)

    @C.check("bnosh4-tc", "bnosh4", "transition times t_c against μ_w",
             "a/(μ_w − 0.33)² with a = 1.07 s: 74, 37, 15, 7.8, 3.3 s at μ_w = 0.45, 0.5, 0.6, 0.7, 0.9",
             "Sec. III C, Fig. bnosh4 (d)", "each within a factor 2 of the paper's curve, and t_c decreasing with μ_w")
    def _():
        with C.figure("bnosh4") as f:
            mu, tc = f["d/mu_w"][()], f["d/t_c"][()]
        keep = np.isfinite(tc) & (tc > 0)
        if keep.sum() < 2:
            raise Missing(f"{keep.sum()} runs with a transition; need 2")
        mu, tc = mu[keep], tc[keep]
        ok = len(mu) >= 2 and bool(np.all(np.diff(tc[np.argsort(mu)]) < 0))
        ref = 1.07 / (mu - 0.33) ** 2
        ok &= bool(np.all((tc / ref >= 0.5) & (tc / ref <= 2.0)))
        return ", ".join(f"{fmt(t, 2)} s (μ_w {m:g})" for m, t in zip(mu, tc)), ok

    @C.check("bnosh5-dte", "bnosh5", "δt_e = t_e − t_c of the delayed dynamics at V = 10 rad/s",
             "≈ 18 ± 4 s in all four cases of Fig. bnosh5", "Sec. III C, after Fig. mu0.45",
             "each within 18 ± 4 s widened by a factor 1.5 (ours is one tangent per run): 9.3–33 s")
    def _():
        out, ok = [], True
        for e in C.R.figures["bnosh5"].groups["runs"]:
            d = C.summary("bnosh5", e.key, "energy")
            dte = C.value(d, "t_e") - C.value(d, "t_c")
            ok &= (14 / 1.5) <= dte <= 22 * 1.5
            out.append(f"{fmt(dte, 2)} s ({e.key.replace('mu=', 'μ_w ')})")
        return ", ".join(out), ok

    @C.check("mu045-tc", "mu0.45", "transition time at μ_w = 0.45 for V = 5, 10, 20 rad/s",
             "t_c ≈ 80 s for all three (weakly V-dependent)", "Sec. III C, Fig. mu0.45 (a)",
             "each t_c 40–160 s, and max/min ≤ 1.5")
    def _():
        keys = [e.key for e in C.R.figures["mu0.45"].groups["V"]]
        tc = [C.value(C.summary("mu0.45", k, "energy", group="V"), "t_c") for k in keys]
        ok = all(40 <= t <= 160 for t in tc) and max(tc) / min(tc) <= 1.5
        return ", ".join(f"{fmt(t, 2)} s ({k})" for k, t in zip(keys, tc)), ok

    @C.check("nosh-regimes", "nosh", "shearing regime of each horizontal-wall setting (elastic side walls)",
             "linear-asymmetric for ε_w 0.6–0.9, β_0w 0–0.9 and μ_w 0.33–0.9; no shearing for μ_w < 0.33",
             "Table nosh", "every run's regime (the figure's classification, recipes/nosh/plot.py) as the table's")
    def _():
        out, ok = [], True
        with C.figure("nosh") as f:
            for g in ("epsilon", "beta0", "mu"):
                for e in C.R.figures["nosh"].groups[g]:
                    r = f[f"{g}/{e.key}/y_vtheta_scaled"].attrs["regime"]
                    r = r.decode() if isinstance(r, bytes) else str(r)
                    v = float(e.key.split("=")[1])
                    want = "no shearing" if g == "mu" and v < 0.33 else "linear-asymmetric"
                    ok &= r == want
                    out.append(f"{e.key} {r}" + ("" if r == want else " (≠)"))
        return ", ".join(out), ok

    # ---------------------------------------------------------------- oscillations and side walls
    def te_trend(group):
        keys = [e.key for e in C.R.figures["bsh"].groups[group]]
        te = [C.value(C.summary("bsh", k, "energy", group=group), "t_e") for k in keys]
        return keys, te

    @C.check("bsh-A", "bsh", "equilibrating time against the oscillation amplitude A (f = 36.6 Hz)",
             "decreases with A, roughly linearly", "Sec. III D, Fig. bsh (b)",
             "t_e at the largest A below t_e at the smallest, and the least-squares line's slope negative")
    def _():
        keys, te = te_trend("A")
        A = [float(k.split("=")[1]) for k in keys]
        ok = te[-1] < te[0] and np.polyfit(A, te, 1)[0] < 0
        return ", ".join(f"{fmt(t, 2)} s ({k})" for k, t in zip(keys, te)), bool(ok)

    @C.check("bsh-f", "bsh", "equilibrating time against the oscillation frequency (A = ⟨d⟩)",
             "decreases with f, more slowly at high f", "Sec. III D, Fig. bsh (d)",
             "t_e at the highest f below t_e at the lowest")
    def _():
        keys, te = te_trend("omega")
        return ", ".join(f"{fmt(t, 2)} s ({k.replace('w=', 'ω=')})" for k, t in zip(keys, te)), te[-1] < te[0]

    def bsh_profiles(group):
        keys = [e.key for e in C.R.figures["bsh"].groups[group]]
        panel = "a" if group == "A" else "c"
        with C.figure("bsh") as f:
            return keys, {k: (f[f"{panel}/{k}/y_vtheta_scaled"][()], f[f"{panel}/{k}/y_nu"][()]) for k in keys}

    @C.check("bsh-A-profiles", "bsh", "velocity and volume fraction profiles against the amplitude A",
             "slip at the bottom wall grows with A; the volume fraction's peak moves away from the "
             "oscillating wall as A increases", "Sec. III D, Fig. bsh (a)",
             "scaled v_θ of bin 1 and the densest bin's number at the largest A above those at the smallest")
    def _():
        keys, p = bsh_profiles("A")
        lo, hi = p[keys[0]], p[keys[-1]]
        slip = (bins(lo[0], f"bsh {keys[0]} velocity", 0), bins(hi[0], f"bsh {keys[-1]} velocity", 0))
        peak = (int(np.nanargmax(lo[1])) + 1, int(np.nanargmax(hi[1])) + 1)
        return (f"bin-1 v {slip[0]:.2f} → {slip[1]:.2f}, densest bin {peak[0]} → {peak[1]} "
                f"({keys[0]} → {keys[-1]})"), slip[1] > slip[0] and peak[1] > peak[0]

    @C.check("bsh-f-profiles", "bsh", "velocity and volume fraction profiles against the frequency",
             "velocity throughout the system increases with f; the volume fraction profiles change very little",
             "Sec. III D, Fig. bsh (c)",
             "mean scaled v_θ at the highest f above that at the lowest; ν profiles within 0.05 of each other in every bin")
    def _():
        keys, p = bsh_profiles("omega")
        v = [float(np.nanmean(p[k][0])) for k in keys]
        nus = np.array([p[k][1] for k in keys])
        spread = float(np.nanmax(nus.max(axis=0) - nus.min(axis=0)))
        return (f"mean v {v[0]:.2f} → {v[-1]:.2f}, ν spread {spread:.3f}"), v[-1] > v[0] and spread <= 0.05

    @C.check("bsw-walls", "bsw", "side-wall properties and the velocity profile (oscillating bottom, no glued)",
             "(b) elastic, smooth: almost all particles move with the shearing velocity; (c) very frictional: "
             "shear almost completely resisted; (a) and (d) alike (μ_s matters, not ε_s)", "Sec. III D, Fig. bsw",
             "(b) scaled v_θ ≥ 0.7 in bins 2–10; (c) mean scaled v_θ ≤ 0.2; (a) vs (d) largest difference ≤ 0.1")
    def _():
        with C.figure("bsw") as f:
            v = {k: f[f"{k}/profiles/y_vtheta_scaled"][()] for k in "abcd"}
        b_min, c_mean = float(np.nanmin(v["b"][1:])), float(np.nanmean(v["c"]))
        ad = float(np.nanmax(np.abs(v["a"] - v["d"])))
        ok = b_min >= 0.7 and c_mean <= 0.2 and ad <= 0.1
        return f"(b) min {b_min:.2f}, (c) mean {c_mean:.2f}, |(a) − (d)| ≤ {fmt(ad, 2)}", ok

    # ---------------------------------------------------------------- wide cell
    @C.check("wide-faster", "wide_01", "velocities in the wide cell against the typical cell",
             "larger in the wide cell (relatively less dissipative side wall)", "Sec. III B",
             "mean scaled v_θ over the bins larger in wide_01 than in gb for at least three of (a)–(d)")
    def _():
        with C.figure("wide_01") as w, C.figure("gb") as g:
            m = {k: (float(np.nanmean(w[f"{k}/profiles/y_vtheta_scaled"][()])),
                     float(np.nanmean(g[f"{k}/profiles/y_vtheta_scaled"][()]))) for k in "abcd"}
        n = sum(a > b for a, b in m.values())
        mean_v = lambda label, k: C.block_sem(label, k, "profiles", lambda b: np.nanmean(b["profiles/steady/y_vtheta_scaled"]))
        e = {k: (mean_v("wide_01", k), mean_v("gb", k)) for k in "abcd"}
        return "wide/typical " + ", ".join(f"{k} {pm(a, e[k][0], 3)}/{pm(b, e[k][1], 3)}" for k, (a, b) in m.items()), n >= 3

    @C.check("wide-inner", "wide_01", "radial volume fraction near the inner cylinder",
             "significant dilation near the inner wall (centrifugal)", "Sec. III B, Fig. wide_01 third row",
             "ν of shell 1 below the mean of shells 2–5 in each of (a)–(d)")
    def _():
        with C.figure("wide_01") as w:
            r = {k: w[f"{k}/r_density/r_nu"][()] for k in "abcd"}
        ok = all(x[0] < np.nanmean(x[1:]) for x in r.values())
        e = {k: [C.block_sem("wide_01", k, "profiles", lambda b: b["profiles/steady/r_nu"][0]),
                 C.block_sem("wide_01", k, "profiles", lambda b: np.nanmean(b["profiles/steady/r_nu"][1:]))]
             for k in "abcd"}
        return ", ".join(f"{k} {pm(x[0], e[k][0], 1, 100)} % vs {pm(np.nanmean(x[1:]), e[k][1], 1, 100)} %"
                         for k, x in r.items()), ok

    @C.check("wide-shells", "wide_01", "velocity profiles inside cylindrical shells 2–5 against the whole cell",
             "changes of the profiles' shape small, if not negligible", "Sec. III B, Fig. wide_01 second row",
             "largest |shell − whole| of the scaled v_θ ≤ 0.1 over shells 2–5 and all bins, in each of (a)–(d)")
    def _():
        with C.figure("wide_01") as w:
            d = {k: max(float(np.nanmax(np.abs(w[f"{k}/shells/shell{i}_vtheta_scaled"][()] -
                                               w[f"{k}/shells/whole_vtheta_scaled"][()]))) for i in range(2, 6))
                 for k in "abcd"}

        def gap(res):  # the same number from one result: shells 2-5 are columns 1-4 of the joint profile
            joint, whole = res["profiles/steady/yr_vtheta_scaled"], res["profiles/steady/y_vtheta_scaled"]
            return float(np.nanmax(np.abs(joint[:, 1:5] - whole[:, None])))
        err = {k: C.block_sem("wide_01", k, "profiles-shells", gap) for k in "abcd"}
        return ", ".join(f"{k} {pm(d[k], err[k])}" for k in "abcd"), all(v <= 0.1 for v in d.values())

    @C.check("wide-teq", "wide_01", "equilibrating times of the wide cell against the typical cell",
             "similar for all four boundary conditions except (b), whose is hugely longer", "Sec. III B",
             "t_e(wide)/t_e(typical) within 0.5–2 for (a), (c), (d) and above 2 for (b)")
    def _():
        r = {k: C.value(C.summary("wide_01", k, "energy"), "t_e") / C.value(C.summary("gb", k, "energy"), "t_e")
             for k in "abcd"}
        ok = all(0.5 <= r[k] <= 2 for k in "acd") and r["b"] > 2
        return ", ".join(f"{k} {r[k]:.2f}" for k in "abcd"), ok

    # ---------------------------------------------------------------- widths against sensor size
    def widths(dt_tw):
        e = C.entry("rms1", "a")
        path = C.R.analysis_file(e.scene, "widths-bottom")
        if not os.path.exists(path):
            raise Missing(f"{path} is missing")
        res = load_result(path)
        dt, area, width = res["widths/dt"], res["widths/area"], res["widths/width"]
        Tw = open_run(C.R.run_file(e.scene)).wall_period  # the period the analysis took its --dts in
        sel = np.isclose(dt, dt_tw * Tw, rtol=1e-6)
        if not sel.any():
            raise Missing(f"no Δt = {dt_tw} T_w among the scale's averaging times")
        return area[sel], width[sel]

    @C.check("rms1-short", "rms1", "width of the bottom-wall stress PDF against the sensor area, Δt = 0.0027 s",
             "∝ A_s^−0.5 for A_s > 20 (eq. width3, uncorrelated contacts)", "Sec. IV A 2, Fig. rms1 (a)",
             "slope of ln width on ln A_s over A_s > 20 within 0.1 of −0.5")
    def _():
        a, w = widths(0.1)
        s = slope(a[a > 20], w[a > 20])
        return f"{s:.2f}", abs(s + 0.5) <= 0.1

    @C.check("rms1-long", "rms1", "the same at Δt = 0.2731 s",
             "slowest decrease, ≈ A_s^−0.21, for 10 < A_s < 100", "Sec. IV A 2, Fig. rms1 (a)",
             "slope over 10 < A_s < 100 within 0.1 of −0.21, and shallower than at Δt = 0.0027 s")
    def _():
        a, w = widths(10)
        m = (a > 10) & (a < 100)
        s = slope(a[m], w[m])
        a0, w0 = widths(0.1)
        s0 = slope(a0[a0 > 20], w0[a0 > 20])
        return f"{s:.2f} (Δt = 0.0027 s: {s0:.2f})", abs(s + 0.21) <= 0.1 and s > s0

    # ---------------------------------------------------------------- constant pressure
    @C.check("cp-width", "f_base_02", "width of the CP whole-wall stress PDF against the CV one",
             "(width_CP − width_CV)/width_CV ∼ 0.1–0.2", "Sec. V, after eq. for σ_n^(CP), Fig. f_base_02 (a)",
             "between 0.05 and 0.3 (the paper's estimate is an order of magnitude)")
    def _():
        with C.figure("f_base_02") as f:
            wcp, wcv = float(f["a/cp/width"][()]), float(f["a/cv/width"][()])
        r = (wcp - wcv) / wcv
        name = "stress-bottom-wall-dt0.04Tw"
        width = {k: [float(b.attrs["summary"]["width"]) for b in C.blocks("f_base_02", k, name)] for k in ("cp", "cv")}
        err = sem([(p - v) / v for p, v in zip(width["cp"], width["cv"])])
        return (f"{pm(r, err)} ({pm(wcp, sem(width['cp']), 3)} vs {pm(wcv, sem(width['cv']), 3)})",
                0.05 <= r <= 0.3)

    @C.check("cp-phase", "f_base_02", "CP stresses by the wall's phase",
             "highest while the wall moves up (into the cell), lowest while it moves down", "Sec. V, Fig. f_base_02 (c)",
             "mean(up) > mean(put) > mean(down)")
    def _():
        with C.figure("f_base_02") as f:
            m = {k: float(f[f"c/{k}/mean"][()]) for k in ("up", "put", "down")}
        return ", ".join(f"{k} {fmt(v)}" for k, v in m.items()), m["up"] > m["put"] > m["down"]

    @C.check("bagnold01-nu", "bagnold01", "volume fraction of the CP cell against V",
             "ν ≈ 53 % at the smallest V (1 rad/s), decreasing with V", "Sec. V A, Fig. bagnold01 (a, b)",
             "ν at the smallest V within 0.03 of 0.53 (if that V is 1 rad/s), and ν at the largest V below it")
    def _():
        with C.figure("bagnold01") as f:
            V, nu = f["a/V"][()], f["a/nu"][()]
        o = np.argsort(V)
        V, nu = V[o], nu[o]
        ok = nu[-1] < nu[0] and (abs(nu[0] - 0.53) <= 0.03 if V[0] == 1 else True)
        return ", ".join(f"{100 * n:.1f} % (V {v:g})" for v, n in zip(V, nu)), bool(ok)

    @C.check("bagnold01-nuratio", "bagnold01", "volume fraction at V = 1 against V = 35 rad/s (CP)",
             "about 1.6 times larger at 1 rad/s", "Sec. V A, after Fig. bagnold01",
             "ν(1)/ν(35) between 1.4 and 1.8 (if the sweep has both)")
    def _():
        with C.figure("bagnold01") as f:
            nu = dict(zip(f["a/V"][()], f["a/nu"][()]))
        if 1 not in nu or 35 not in nu:
            raise Missing("the sweep lacks V = 1 or V = 35 rad/s at this scale")
        r = nu[1] / nu[35]
        return f"{r:.2f} ({100 * nu[1]:.1f} % / {100 * nu[35]:.1f} %)", 1.4 <= r <= 1.8

    @C.check("widths-V", "bagnold01, cv", "width of the whole-wall stress PDF against V, CP and CV",
             "widths increase as V decreases, in both", "Sec. V A, Figs. bagnold01 (c), cv (c)",
             "width at the smallest V above that at the largest, CP and CV (ν = 40 %)")
    def _():
        out, ok = [], True
        for label, group in (("bagnold01", "runs"), ("cv", "nu=0.4")):
            es = C.R.figures[label].groups[group]
            V = [C.R.scenes[e.scene].V for e in es]
            w = [C.value(C.summary(label, e.key, "stress-bottom-wall-dt0.04Tw", group=group), "width") for e in es]
            lo, hi = int(np.argmin(V)), int(np.argmax(V))
            ok &= w[lo] > w[hi]
            out.append(f"{'CP' if label == 'bagnold01' else 'CV'} {fmt(w[lo])} (V {V[lo]:g}) vs {fmt(w[hi])} (V {V[hi]:g})")
        return "; ".join(out), ok

    # ---------------------------------------------------------------- Bagnold scaling (CV)
    for nu, b_p in ((0.4, 2.20), (0.5, 2.18)):
        @C.check(f"cv-b-nu{nu}", "cv", f"Bagnold exponent at ν = {100 * nu:.0f} %",
                 f"⟨σ⟩ = a V^b, b = {b_p} ± 0.2", "Sec. V A, Fig. cv (a)",
                 "|b − b_paper| ≤ 2 √(0.2² + σ_b²)")
        def _(nu=nu, b_p=b_p):
            d = C.fit(f"cv-bagnold-nu{nu}")
            b, e = C.value(d, "b"), C.value(d, "b_error")
            return f"b = {b:.2f} ± {e:.2f} over {d['runs']} runs", abs(b - b_p) <= 2 * math.hypot(0.2, e)

    @C.check("cv-ratio", "cv", "stress at ν = 50 % against ν = 40 %, V = 10 rad/s",
             "a(50 %) 10^2.18 / (a(40 %) 10^2.20) = 0.201·151/(0.015·158) ≈ 12.8 from the paper's fits "
             "(the ratio does not depend on the stress unit)", "Sec. V A, Fig. cv (a)",
             "within a factor 1.5 of 12.8")
    def _():
        with C.figure("cv") as f:
            g4, g5 = f["a/nu0.4"], f["a/nu0.5"]
            s4 = dict(zip(g4["V"][()], g4["sigma"][()]))
            s5 = dict(zip(g5["V"][()], g5["sigma"][()]))
        if 10 not in s4 or 10 not in s5:
            raise Missing("V = 10 rad/s is not in both sweeps at this scale")
        r = s5[10] / s4[10]
        return f"{r:.1f} ({fmt(s5[10])} / {fmt(s4[10])} ρ_s⟨d⟩²/s²)", 12.8 / 1.5 <= r <= 12.8 * 1.5

    @C.check("cv-a", "cv", "Bagnold prefactor at ν = 40 %",
             "a = 0.015 (units of V and σ in the fit not stated)", "Sec. V A",
             "reported only: with V in rad/s and σ in ρ_s⟨d⟩²/s² the paper's fit gives 2.4 at V = 10, "
             "two orders below its own CP set point 222 for that cell, so its fit used other units")
    def _():
        d = C.fit("cv-bagnold-nu0.4")
        a, e = C.value(d, "a"), C.value(d, "a_error")
        return f"a = {fmt(a)} ± {fmt(e, 2)} (V in rad/s)", None


def write(C: Checks, scale, out):
    n = {s: sum(r["status"] == s for r in C.rows) for s in ("agrees", "differs", "inconclusive", "reported", "n/a")}
    lines = [f"# The paper's numbers against the {scale} scale",
             "",
             f"Made by `recipes/validate.py` from `{C.R.results}/{scale}/` (docs/validation.md). "
             f"{n['agrees']} agree, {n['differs']} differ, {n['inconclusive']} inconclusive, "
             f"{n['reported']} reported only, {n['n/a']} not available.",
             "",
             "| id | figure | quantity | the paper | where | criterion | ours | |",
             "|---|---|---|---|---|---|---|---|"]
    for r in C.rows:
        cells = [r[k].replace("|", "\\|") for k in ("id", "figure", "what", "paper", "source", "criterion", "ours")]
        lines.append("| " + " | ".join(cells) + f" | {r['status']} |")
    # Both files written beside their names, then renamed: a failed write leaves no half table.
    tmp, tmp_json = out + ".tmp", out + ".json.tmp"
    try:
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        with open(tmp_json, "w") as f:
            json.dump({"scale": scale, "counts": n, "rows": C.rows}, f, indent=1, ensure_ascii=False)
        os.replace(tmp_json, out + ".json")
        os.replace(tmp, out)
    except OSError as e:
        for p in (tmp, tmp_json):
            if os.path.exists(p):
                os.remove(p)
        print(f"validate.py: {out}: cannot write the table ({e.strerror or e})", file=sys.stderr)
        sys.exit(4)
    return n


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):  # one line naming what was wrong, exit status 2 (as the programs)
        print(f"validate.py: {message}", file=sys.stderr)
        sys.exit(2)


def main():
    ap = OneLineParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scale", required=True, choices=registry.SCALES)
    ap.add_argument("--results", default="results", help="the workflow's results directory")
    ap.add_argument("--bindir", help="where shearcell is, for the scenes' configurations "
                    "(default $SHEARCELL_BINDIR or build/bin)")
    ap.add_argument("--out", required=True, help="the Markdown report (OUT.json beside it)")
    a = ap.parse_args()
    if not os.path.isdir(os.path.join(a.results, a.scale)):
        ap.error(f"--results {a.results}: no directory {a.scale}/ in it")
    C = Checks(registry.Registry(a.scale, results=a.results, bindir=a.bindir))
    build(C)
    n = write(C, a.scale, a.out)
    print(f"validate.py: {a.out}: {n['agrees']} agree, {n['differs']} differ, {n['inconclusive']} inconclusive, "
          f"{n['reported']} reported only, "
          f"{n['n/a']} not available")


if __name__ == "__main__":
    main()
