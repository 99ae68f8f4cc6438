"""The per-run offset of the Husky's held-out charge errors: what logged signal could explain
it (docs/measurements.md, "The per-run offset: what was tried").

Everything is leave-one-run-out per terrain, as ``husky_intervals.py``: each shared run is
held out and the other runs of its terrain calibrate the model. In one run of this script:

1. **The shipped model** (chapter + ``side-no-load-current`` + ``motoring-only-current``,
   free mu, K, c_rr, i_0l, i_0r, i_gen): every fold fitted, the held-out run compared with
   its 95 % charge interval (``husky_intervals.fold``). Its fold values feed the diagnostics.
2. **Warm-up** within a run: the steady straight motoring residual (demeaned per run)
   regressed on ``exp(-t/tau)`` (tau 30-300 s, t since the log's start) and on the charge
   drawn since the start; the residual of every motoring sample in 100 s blocks of the
   long runs.
3. **Braking-side chatter**: the reported current of a generating motor by its wheel speed
   and by its armature current; the per-run mean report.
4. **Per-run features** (mean speed, share of turning and of turns in place, braking share,
   wheel-speed ripple on straights as a roughness proxy, duration, run index) against the
   held-out charge error and the steady straight offset.
5. **Candidates, leave-one-run-out with their intervals** (each an effect defined here, not
   in the library; fitted with the other free parameters in every fold):

   * ``cold-start-current``: a no-load current decaying from the log's start,
     ``i_s += a exp(-t/tau) sign(omega_s)``, tau = 120 s fixed, ``a`` free in [-3, 3] A
     (a cold gearbox draws more; a negative value would be unphysical);
   * ``braking-chatter-current`` (replaces ``motoring-only-current``): a generating motor
     reports ``i_gc + k |i_s| exp(-|omega_s| / omega_c)``: a slow braking wheel's speed
     loop alternates between braking and driving, and the driving pulses carry a share of
     the braking current, more the slower the wheel (free i_gc, k, omega_c).

6. **Checks** with the shipped folds' values: the braking report alone, leave one run out
   (``braking_two_stage``: constant, speed, speed x current; per terrain and pooled over
   the terrains as a property of the drive); a linear regression of the training runs'
   relative charge errors on a per-run feature (``regression_loo``: run index, share of
   turns in place, current scatter on straights), to see whether a correlation carries
   over to the held-out run; the turns in place (``diagnostics.turns_in_place``).

    python3 docs/measurements/husky_offset.py [--terrains asphalt,flooring,ice] [--json OUT] [--skip-candidates]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import husky_intervals as H
from skidsteer.model.effect_api import EffectBase, param

DATA = H.DATA
FREE = ["mu", "K", "c_rr", "i_0l", "i_0r", "i_gen"]


def _sgn(x: Any) -> Any:
    from skidsteer.model.effect_api import SIGN_SPEED

    return np.tanh(np.asarray(x, float) / SIGN_SPEED)


class ColdStartCurrent(EffectBase):
    """A no-load current decaying from the log's start: ``i_s += a exp(-t/tau) sign(omega_s)``.

    Attributes
    ----------
    params : dict of str to Parameter
        ``cs_a`` [A], in [-3, 3]: the extra current at t = 0; ``cs_tau`` [s], fixed 120 s.
    """

    name = "cold-start-current"
    explain = "extra friction current of a cold gearbox, decaying from the start of the log"
    physics = "i_s = i_model,s + a exp(-t/tau) sign(omega_s)"
    params = {"cs_a": param(0.0, "A", -3.0, 3.0, "extra current at the log's start"),
              "cs_tau": param(120.0, "s", 1.0, 3600.0, "decay time", vary=False)}
    typical = {"cs_a": 0.5, "cs_tau": 120.0}

    def electrical(self, ctx, values: Mapping[str, float], i_l, i_r, u_l, u_r):
        t = np.asarray(ctx.t, float)
        d = values["cs_a"] * np.exp(-(t - (t.min() if t.size else 0.0)) / values["cs_tau"])
        dl, dr = d * _sgn(ctx.omega_l), d * _sgn(ctx.omega_r)
        R = ctx.vehicle.R_e
        return i_l + dl, i_r + dr, u_l + R * dl, u_r + R * dr


class BrakingChatterCurrent(EffectBase):
    """Motoring-only report with a slow braking wheel's speed-loop chatter.

    A generating motor reports ``i_gc + k |i_s| exp(-|omega_s| / omega_c)`` (sign of
    ``i_s``); a motoring one reports ``i_s``. ``k = 0`` is ``motoring-only-current``.

    Attributes
    ----------
    params : dict of str to Parameter
        ``i_gc`` [A] in [0, 3]; ``ch_k`` [1] in [0, 2]; ``ch_w`` [rad/s] in [0.05, 5].
    """

    name = "braking-chatter-current"
    explain = "a braking motor reports a constant plus the driving pulses of a chattering speed loop, more at a slow wheel"
    physics = "reported |i_s| = i_gc + k |i_s| exp(-|omega_s|/omega_c) when i_s omega_s < 0, else |i_s|"
    params = {"i_gc": param(0.8, "A", 0.0, 3.0, "report of a braking motor at speed"),
              "ch_k": param(0.3, "1", 0.0, 2.0, "share of the braking current reported as driving pulses at standstill"),
              "ch_w": param(0.5, "rad/s", 0.05, 5.0, "wheel speed below which the loop chatters")}
    typical = {"i_gc": 0.6, "ch_k": 0.5, "ch_w": 0.5}

    def electrical(self, ctx, values: Mapping[str, float], i_l, i_r, u_l, u_r):
        out = []
        for w, i in ((ctx.omega_l, i_l), (ctx.omega_r, i_r)):
            i = np.asarray(i, float)
            w = np.asarray(w, float)
            rep = values["i_gc"] + values["ch_k"] * np.abs(i) * np.exp(-np.abs(w) / values["ch_w"])
            out.append(np.where(i * w < 0, rep * np.sign(i), i))
        return out[0], out[1], u_l, u_r


def candidate_models() -> dict[str, tuple[list, list[str]]]:
    """Effects and free parameters of the shipped model and of each candidate."""
    from skidsteer.model.effects import library

    lib = library()
    snl, mo = lib["side-no-load-current"], lib["motoring-only-current"]
    return {
        "shipped": ([snl, mo], FREE),
        "cold-start-current": ([snl, ColdStartCurrent(), mo], FREE + ["cs_a"]),
        "braking-chatter-current": ([snl, BrakingChatterCurrent()], ["mu", "K", "c_rr", "i_0l", "i_0r", "i_gc", "ch_k", "ch_w"]),
    }


def loo(v, terrains, effects, free, label) -> dict:
    """Leave-one-run-out folds (``husky_intervals.fold``) of one model on every terrain, with
    asphalt's constructed turn-heavy run."""
    from skidsteer.model import params as P
    from skidsteer.model.measurement.logs import read_log

    out = {}
    for ter in terrains:
        t = P.terrain(ter, vehicle="husky-a200")
        files = sorted((DATA / ter).glob("run_*.csv"))
        logs = [read_log(f, vehicle=v) for f in files]
        rows = []
        for k, test in enumerate(logs):
            rows.append(H.fold(v, t, [L for j, L in enumerate(logs) if j != k], test, effects, free))
            r = rows[-1]
            print(f"[{label}] {ter} {r['run']}: {r['measured_vs_predicted_pct']:+.1f} % in +-{r['charge_interval_pct'][1]:.1f} inside={r['inside']} "
                  + " ".join(f"{p}={r['values'][p]:.3g}" for p in free if p not in ("mu", "K", "c_rr")), file=sys.stderr)
        if ter == "asphalt":
            with tempfile.TemporaryDirectory() as d:
                heavy = read_log(H.turn_heavy_run(files[1], Path(d) / "asphalt_run_01_turns.csv", v), vehicle=v)
                r = H.fold(v, t, [L for j, L in enumerate(logs) if j != 1], heavy, effects, free)
            r["run"] = "run_01 turn-heavy stretches (constructed)"
            rows.append(r)
        out[ter] = rows
    return out


def summarise(folds: dict) -> dict:
    """Held-out charge errors (shared runs; measured vs predicted, the interval's quantity
    100 (measured / predicted - 1)) and intervals (with the constructed run) per terrain and in all."""
    def block(rows):
        shared = [r for r in rows if r["run"].endswith(".csv")]
        e = np.array([r["measured_vs_predicted_pct"] for r in shared])
        hw = [r["charge_interval_pct"][1] for r in rows if r["charge_interval_pct"]]
        return {"errors_pct": [round(float(x), 2) for x in e], "mean_abs_error_pct": float(np.mean(np.abs(e))),
                "rms_error_pct": float(np.sqrt(np.mean(e**2))), "abs_error_le_5": int(np.sum(np.abs(e) <= 5)), "runs": int(e.size),
                # compare's charge_error_pct, 100 (predicted / measured - 1), as husky_intervals.py counts it (with the constructed run)
                "abs_charge_error_pct_le_5": int(sum(abs(r["charge_error_pct"]) <= 5 for r in rows)),
                "inside": int(sum(r["inside"] for r in rows)), "cases": len(rows), "mean_half_width_pct": float(np.mean(hw))}
    s = {ter: block(rows) for ter, rows in folds.items()}
    s["all"] = block([r for rows in folds.values() for r in rows])
    return s


def prediction(v, ter, run, values, effects):
    """One-step prediction of a run with a fold's values: (log, prepared, prediction, features)."""
    from skidsteer.model import params as P
    from skidsteer.model.measurement.compare_interval import log_features
    from skidsteer.model.measurement.logs import read_log
    from skidsteer.model.measurement.predict import one_step, prepare
    from skidsteer.model.robot import DriveModel

    veh, tt = P.with_values(v, P.terrain(ter, vehicle="husky-a200"), {k: x for k, x in values.items() if k in P.PARAMETER_SPEC})
    ev = {k: x for k, x in values.items() if k not in P.PARAMETER_SPEC}
    L = read_log(DATA / ter / run, vehicle=v)
    prep = prepare(L, veh)
    pr = one_step(prep, DriveModel(veh, tt, effects, ev))
    return L, prep, pr, log_features(prep, pr, veh), veh, tt, ev


def diagnostics(v, folds: dict, effects) -> dict:
    """Warm-up regressions, braking-side report tables and per-run features (sections 2-4 of
    the module docstring), each run predicted with its own fold's values."""
    from scipy.stats import pearsonr, spearmanr
    from skidsteer.model.measurement.predict import one_step
    from skidsteer.model.robot import DriveModel

    taus = (30.0, 60.0, 120.0, 300.0)
    warm = {tau: [] for tau in taus}
    cum = []
    blocks = {}
    gen_pool = {}
    feats = {}
    pivots: dict = {}
    for ter, rows in folds.items():
        gp = []
        shared = [r for r in rows if r["run"].endswith(".csv")]
        for idx, r in enumerate(shared):
            L, prep, pr, F, veh, tt, ev = prediction(v, ter, r["run"], r["values"], effects)
            m = pr.mask
            w = prep.weights[m]
            tm = prep.t[m]
            il, ir = np.abs(L["i_l"][m]), np.abs(L["i_r"][m])
            rl, rr = il - np.abs(pr.left.i[m]), ir - np.abs(pr.right.i[m])
            man = np.asarray(F["maneuver"])
            brk = np.asarray(F["braking"])
            bl, br = np.isin(brk, ["left motor", "both"]), np.isin(brk, ["right motor", "both"])
            dom = np.maximum(np.abs(prep.domega_l[m]), np.abs(prep.domega_r[m]))
            steady = (man == "straight") & (dom < 1.0) & ~bl & ~br
            s = rl + rr
            dt = np.r_[np.diff(L.t), 0.0]
            qcum = np.cumsum((np.abs(L["i_l"]) + np.abs(L["i_r"])) * dt)[m]
            if steady.sum() >= 20:
                y = s[steady] - s[steady].mean()
                for tau in taus:
                    x = np.exp(-tm[steady] / tau)
                    warm[tau].append((r["run"], ter, x - x.mean(), y))
                x = qcum[steady]
                cum.append((x - x.mean(), y))
            # motoring residual (both sides, motoring samples) in 100 s blocks of the long runs
            if w.sum() > 300:
                mot = np.r_[rl[~bl], rr[~br]]
                mw = np.r_[w[~bl], w[~br]]
                mt = np.r_[tm[~bl], tm[~br]]
                k = np.floor(mt / 100.0).astype(int)
                blocks[f"{ter}/{r['run']}"] = [float(np.sum(mw[k == j] * mot[k == j]) / np.sum(mw[k == j])) for j in range(k.max() + 1) if np.sum(mw[k == j]) > 20]
            # braking side: reported current of a generating motor (armature current of the
            # model without the motoring-only report)
            base = one_step(prep, DriveModel(veh, tt, effects[:1], ev))
            for side, om, ia, im in (("l", prep.omega_l, base.left.i, L["i_l"]), ("r", prep.omega_r, base.right.i, L["i_r"])):
                g = base.mask & (ia * om < 0)
                raw = L["omega_" + side]
                rip = np.zeros_like(raw)
                rip[1:-1] = np.abs(raw[1:-1] - 0.5 * (raw[:-2] + raw[2:]))  # sample-to-sample ripple of the logged wheel speed
                gp += list(zip(np.abs(om[g]), np.abs(ia[g]), np.abs(im[g]), rip[g], [r["run"]] * int(g.sum())))
            # features
            st_raw = np.zeros(len(L), bool)
            st_raw[np.flatnonzero(m)[man == "straight"]] = True
            sel = st_raw[1:-1]
            d2 = np.r_[np.abs(np.diff(L["omega_l"], 2))[sel], np.abs(np.diff(L["omega_r"], 2))[sel]]
            ok = np.flatnonzero(m)[steady]
            ok = ok[(ok > 0) & (ok < len(L) - 1)]
            # white scatter of the reported current on steady straights (second differences / sqrt 6)
            scat = [np.abs(L[c]) for c in ("i_l", "i_r")]
            scat = float(np.sqrt(np.mean([np.mean((x[ok - 1] - 2 * x[ok] + x[ok + 1]) ** 2) / 6 for x in scat]))) if ok.size >= 20 else None
            Qp = float(np.sum(w * (np.abs(pr.left.i[m]) + np.abs(pr.right.i[m]))))
            piv = man == "turn in place"
            if piv.sum() >= 3:
                sp_ = piv & (dom < 1.0)
                out_piv = pivots.setdefault(f"{ter}/{r['run']}", {})
                out_piv.update({"samples": int(piv.sum()), "transient_share": float(np.mean(dom[piv] > 2.0)),
                                "mean_residual_a": float(np.mean(s[piv])), "steady_samples": int(sp_.sum())})
                if sp_.any():
                    out_piv["steady_measured_a"] = float(np.mean((il + ir)[sp_]))
                    out_piv["steady_predicted_a"] = float(np.mean((np.abs(pr.left.i[m]) + np.abs(pr.right.i[m]))[sp_]))
            feats[f"{ter}/{r['run']}"] = {
                "terrain": ter, "index": idx, "error_pct": r["measured_vs_predicted_pct"],
                "steady_offset_a": float(np.mean(s[steady])) if steady.sum() >= 20 else None,
                "mean_speed_m_s": float(np.sum(w * np.abs(veh.r * (prep.omega_l[m] + prep.omega_r[m]) / 2)) / w.sum()),
                "turning_share": float(w[man != "straight"].sum() / w.sum()),
                "turn_in_place_share": float(w[man == "turn in place"].sum() / w.sum()),
                "braking_share": float((w[bl].sum() + w[br].sum()) / (2 * w.sum())),
                "straight_ripple_rad_s": float(np.mean(d2)) if sel.sum() > 10 else None,
                "duration_s": float(w.sum()),
                "straight_current_scatter_a": scat,
                "predicted_c": Qp,
            }
        gen_pool[ter] = gp
    out: dict = {"warm_up": {}, "blocks_100s_a": blocks, "braking_report": {}, "features": feats, "correlations": {}, "turns_in_place": pivots}
    for tau, lst in warm.items():
        x = np.concatenate([a for _, _, a, _ in lst])
        y = np.concatenate([b for _, _, _, b in lst])
        b = float(x @ y / (x @ x))
        e = y - b * x
        by_ter = {}
        for ter in folds:
            xt = np.concatenate([a for _, tr, a, _ in lst if tr == ter] or [np.zeros(0)])
            yt = np.concatenate([bb for _, tr, _, bb in lst if tr == ter] or [np.zeros(0)])
            if xt.size > 2 and xt @ xt > 1e-9:
                bt = float(xt @ yt / (xt @ xt))
                et = yt - bt * xt
                by_ter[ter] = {"coef_a": bt, "se_a": float(math.sqrt(et @ et / (yt.size - 1) / (xt @ xt)))}
        out["warm_up"][f"exp(-t/{tau:g} s)"] = {"coef_a": b, "se_a": float(math.sqrt(e @ e / (y.size - 1) / (x @ x))), "samples": int(y.size), "runs": len(lst),
                                                  "by_terrain": by_ter,
                                                  "per_run_coef_a": {f"{ter}/{run}": (float(a @ bb / (a @ a)) if a @ a > 1e-3 else None) for run, ter, a, bb in lst}}
    x = np.concatenate([a for a, _ in cum])
    y = np.concatenate([b for _, b in cum])
    b = float(x @ y / (x @ x))
    e = y - b * x
    out["warm_up"]["charge since start"] = {"coef_a_per_c": b, "se_a_per_c": float(math.sqrt(e @ e / (y.size - 1) / (x @ x)))}
    se, ie = [0, 0.5, 1, 1.5, 2, 1e9], [0, 3, 6, 9, 1e9]
    for ter, gp in gen_pool.items():
        sp, ia, im, rip = (np.array([g[j] for g in gp], float) for j in range(4))
        runs = np.array([g[4] for g in gp])
        tab = {}
        for slo, shi in zip(se[:-1], se[1:]):
            for lo, hi in zip(ie[:-1], ie[1:]):
                sel = (sp >= slo) & (sp < shi) & (ia >= lo) & (ia < hi)
                if sel.sum() >= 5:
                    tab[f"|omega| {slo:g}-{shi:g} rad/s, |i_arm| {lo:g}-{hi:g} A"] = {"n": int(sel.sum()), "mean_report_a": float(im[sel].mean()),
                                                                                    "share_above_3a": float(np.mean(im[sel] > 3))}
        by_ripple = {}
        for lo, hi in zip([0, 0.01, 0.05, 0.1, 0.2, 0.5], [0.01, 0.05, 0.1, 0.2, 0.5, 1e9]):
            sel = (rip >= lo) & (rip < hi)
            if sel.sum() >= 5:
                by_ripple[f"ripple {lo:g}-{hi:g} rad/s"] = {"n": int(sel.sum()), "mean_report_a": float(im[sel].mean()), "share_above_3a": float(np.mean(im[sel] > 3))}
        per_run = {run: {"n": int((runs == run).sum()), "mean_report_a": float(im[runs == run].mean()), "share_above_3a": float(np.mean(im[runs == run] > 3)),
                         "mean_abs_omega": float(sp[runs == run].mean()), "mean_ripple_rad_s": float(rip[runs == run].mean())}
                   for run in sorted(set(runs))}
        out["braking_report"][ter] = {"samples": int(sp.size), "table": tab, "by_ripple": by_ripple, "per_run": per_run}
    for target in ("error_pct", "steady_offset_a"):
        cor = {}
        for k in ("index", "mean_speed_m_s", "turning_share", "turn_in_place_share", "braking_share", "straight_ripple_rad_s", "straight_current_scatter_a", "duration_s"):
            xs, ys, per = [], [], {}
            for ter in folds:
                F = [f for f in feats.values() if f["terrain"] == ter and f[k] is not None and f[target] is not None]
                if len(F) < 3:
                    continue
                x = np.array([f[k] for f in F], float)
                y = np.array([f[target] for f in F], float)
                per[ter] = float(spearmanr(x, y)[0]) if np.ptp(x) > 0 else None
                if np.std(x) > 0 and np.std(y) > 0:
                    xs += list((x - x.mean()) / x.std())
                    ys += list((y - y.mean()) / y.std())
            rp = pearsonr(xs, ys) if len(xs) >= 4 else (math.nan, math.nan)
            cor[k] = {"spearman_by_terrain": per, "pooled_within_terrain_r": float(rp[0]), "p": float(rp[1]), "n": len(xs)}
        out["correlations"][target] = cor
    return out


def braking_two_stage(v, folds: dict, effects) -> dict:
    """The braking report alone, leave one run out: with every other parameter at the
    fold's values, the generating motors' report of the training runs is fitted by least
    squares as a constant (``i_gen``, the shipped form), ``i_gc + k exp(-|omega|/omega_c)``
    (speed only) or ``i_gc + k |i_arm| exp(-|omega|/omega_c)`` (the candidate's form), and
    the held-out run's charge is predicted with it."""
    from scipy.optimize import least_squares
    from skidsteer.model.measurement.predict import one_step
    from skidsteer.model.robot import DriveModel

    forms = {"constant": ([1.0], [0.0], [3.0]), "speed": ([1.0, 2.0, 0.5], [0.0, 0.0, 0.05], [3.0, 20.0, 5.0]),
             "speed x current": ([0.5, 0.3, 0.5], [0.0, 0.0, 0.05], [3.0, 2.0, 5.0])}

    def report(p, form, om, ia):
        if form == "constant":
            return p[0] + 0.0 * om
        return p[0] + p[1] * (ia if form == "speed x current" else 1.0) * np.exp(-om / p[2])

    out: dict = {}
    for ter, rows in folds.items():
        shared = [r for r in rows if r["run"].endswith(".csv")]
        errs: dict = {f: [] for f in forms}
        for k, r in enumerate(shared):
            runs = []
            for q in shared:
                L, prep, _, _, veh, tt, ev = prediction(v, ter, q["run"], r["values"], effects)
                base = one_step(prep, DriveModel(veh, tt, effects[:1], ev))  # armature currents, no motoring-only report
                runs.append([(base.mask, ia * om < 0, np.abs(om), np.abs(ia), np.abs(L[c]), prep.weights)
                             for om, ia, c in ((prep.omega_l, base.left.i, "i_l"), (prep.omega_r, base.right.i, "i_r"))])
            for form, (p0, lo, hi) in forms.items():
                def resid(p, form=form, runs=runs, k=k):
                    return np.concatenate([np.sqrt(w[mk & g]) * (im[mk & g] - report(p, form, om[mk & g], ia[mk & g]))
                                           for j, d in enumerate(runs) if j != k for mk, g, om, ia, im, w in d])
                p = least_squares(resid, p0, bounds=(lo, hi)).x
                Qp = sum(float(np.sum(w[mk] * np.where(g, report(p, form, om, ia), ia)[mk])) for mk, g, om, ia, im, w in runs[k])
                Qm = sum(float(np.sum(w[mk] * im[mk])) for mk, g, om, ia, im, w in runs[k])
                errs[form].append(100.0 * (Qm / Qp - 1.0))
        out[ter] = {f: {"errors_pct": [round(float(x), 2) for x in e], "mean_abs_error_pct": float(np.mean(np.abs(e))), "rms_error_pct": float(np.sqrt(np.mean(np.square(e))))}
                    for f, e in errs.items()}
    # a property of the drive, not of the terrain: the report's parameters fitted on every
    # other shared run of all terrains (each run's armature currents from the fold of its
    # own terrain that holds out the same run of that terrain, so the held-out run is never seen)
    allruns = [(ter, r) for ter, rows in folds.items() for r in rows if r["run"].endswith(".csv")]
    pooled: dict = {}
    cache: dict = {}

    def gen(ter, run, values):
        key = (ter, run, id(values))
        if key not in cache:
            L, prep, _, _, veh, tt, ev = prediction(v, ter, run, values, effects)
            base = one_step(prep, DriveModel(veh, tt, effects[:1], ev))
            cache[key] = [(base.mask, ia * om < 0, np.abs(om), np.abs(ia), np.abs(L[c]), prep.weights)
                          for om, ia, c in ((prep.omega_l, base.left.i, "i_l"), (prep.omega_r, base.right.i, "i_r"))]
        return cache[key]

    for ter, r in allruns:
        train = [gen(q_ter, q["run"], r["values"] if q_ter == ter else q["values"]) for q_ter, q in allruns if not (q_ter == ter and q["run"] == r["run"])]
        own = gen(ter, r["run"], r["values"])
        for form, (p0, lo, hi) in forms.items():
            def resid(p, form=form, train=train):
                return np.concatenate([np.sqrt(w[mk & g]) * (im[mk & g] - report(p, form, om[mk & g], ia[mk & g])) for d in train for mk, g, om, ia, im, w in d])
            p = least_squares(resid, p0, bounds=(lo, hi)).x
            Qp = sum(float(np.sum(w[mk] * np.where(g, report(p, form, om, ia), ia)[mk])) for mk, g, om, ia, im, w in own)
            Qm = sum(float(np.sum(w[mk] * im[mk])) for mk, g, om, ia, im, w in own)
            d = pooled.setdefault(ter, {}).setdefault(form, {"errors_pct": [], "params": []})
            d["errors_pct"].append(round(100.0 * (Qm / Qp - 1.0), 2))
            d["params"].append([round(float(x), 3) for x in p])
    for ter, fs in pooled.items():
        for d in fs.values():
            e = np.array(d["errors_pct"])
            d["mean_abs_error_pct"] = float(np.mean(np.abs(e)))
            d["rms_error_pct"] = float(np.sqrt(np.mean(e**2)))
    out["pooled_over_terrains"] = pooled
    return out


def regression_loo(v, folds: dict, effects, features: dict) -> dict:
    """Would a per-run feature predict the held-out error? For each held-out run, the fold's
    model (fitted without it) gives every training run's in-sample relative charge error;
    those are regressed linearly on the feature and the held-out prediction is scaled by the
    regression's value at the held-out run's feature. A regression, not physics: it measures
    whether the correlation survives leave-one-run-out, not a candidate to ship."""
    out = {}
    for k in ("index", "turn_in_place_share", "straight_current_scatter_a"):
        res = {}
        for ter, rows in folds.items():
            shared = [r for r in rows if r["run"].endswith(".csv")]
            errs = []
            for r in shared:
                xk = features[f"{ter}/{r['run']}"][k]
                if xk is None:
                    errs.append(r["measured_vs_predicted_pct"])
                    continue
                xs, es = [], []
                for q in shared:
                    if q["run"] == r["run"] or features[f"{ter}/{q['run']}"][k] is None:
                        continue
                    L, prep, pr, _, _, _, _ = prediction(v, ter, q["run"], r["values"], effects)
                    m = pr.mask
                    wq = prep.weights[m]
                    meas = float(np.sum(wq * (np.abs(L["i_l"][m]) + np.abs(L["i_r"][m]))))
                    pred = float(np.sum(wq * (np.abs(pr.left.i[m]) + np.abs(pr.right.i[m]))))
                    xs.append(features[f"{ter}/{q['run']}"][k])
                    es.append(meas / pred - 1.0)
                if len(xs) >= 2 and np.ptp(xs) > 0:
                    b, a0 = np.polyfit(xs, es, 1)
                    corr = a0 + b * xk
                else:
                    corr = float(np.mean(es)) if es else 0.0
                errs.append(100.0 * ((1 + r["measured_vs_predicted_pct"] / 100.0) / (1 + corr) - 1.0))
            e = np.array(errs)
            res[ter] = {"errors_pct": [round(float(x), 2) for x in e], "mean_abs_error_pct": float(np.mean(np.abs(e))), "rms_error_pct": float(np.sqrt(np.mean(e**2))),
                        "abs_error_le_5": int(np.sum(np.abs(e) <= 5))}
        out[k] = res
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--terrains", default="asphalt,flooring,ice")
    ap.add_argument("--json", default=str(HERE / "husky_offset.json"))
    ap.add_argument("--skip-candidates", action="store_true")
    a = ap.parse_args(argv)
    from skidsteer.model import params as P

    v = P.vehicle("husky-a200")
    terrains = a.terrains.split(",")
    models = candidate_models()
    out: dict = {"loo": {}, "summary": {}}
    eff, free = models["shipped"]
    folds = loo(v, terrains, eff, free, "shipped")
    out["summary"]["shipped"] = summarise(folds)
    out["loo"]["shipped"] = [{"terrain": ter, "run": r["run"], "measured_vs_predicted_pct": r["measured_vs_predicted_pct"], "charge_interval_pct": r["charge_interval_pct"],
                              "inside": r["inside"], "values": {k: r["values"][k] for k in free}} for ter, rows in folds.items() for r in rows]
    out["diagnostics"] = diagnostics(v, folds, eff)
    out["regression_loo"] = regression_loo(v, folds, eff, out["diagnostics"]["features"])
    out["braking_two_stage"] = braking_two_stage(v, folds, eff)
    print(json.dumps(out["braking_two_stage"]), file=sys.stderr)
    print(json.dumps(out["regression_loo"]), file=sys.stderr)
    if not a.skip_candidates:
        for name, (eff_c, free_c) in models.items():
            if name == "shipped":
                continue
            fc = loo(v, terrains, eff_c, free_c, name)
            out["summary"][name] = summarise(fc)
            out["loo"][name] = [{"terrain": ter, "run": r["run"], "measured_vs_predicted_pct": r["measured_vs_predicted_pct"], "charge_interval_pct": r["charge_interval_pct"],
                                 "inside": r["inside"], "values": {k: r["values"][k] for k in free_c}} for ter, rows in fc.items() for r in rows]
            Path(a.json).write_text(json.dumps(out, indent=1))
    for name, s in out["summary"].items():
        print(name, json.dumps({k: {kk: (round(vv, 2) if isinstance(vv, float) else vv) for kk, vv in d.items()} for k, d in s.items()}), file=sys.stderr)
    Path(a.json).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
