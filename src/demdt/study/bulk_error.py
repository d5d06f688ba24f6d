"""Which binary-collision metric predicts the bulk error? (issue 10 section 3; ``demdt study bulk-error``)

For each built-in ``demdt verify`` case (drum, hopper, packed bed) the case is run in LIGGGHTS at a
ladder of time steps, denser than ``verify``'s and reaching past demdt's step (:data:`PLANS`: factors of
demdt's step, EDEM's 20 % Rayleigh and the reference t_c/50), and each run's bulk observables are compared
with the reference exactly as ``demdt verify`` compares them (:func:`demdt.verify.ladder.compare`: block
averages, blocking standard errors, the difference in combined standard errors z and in percent).

At every rung's step, every binary-collision metric of :mod:`demdt.metrics` is evaluated on the case's own
contacts and speed range by :func:`demdt.recommend` (``evaluate_steps``): worst over the pairs, 5 speeds,
24 phases and the impact-angle axis 0-80 degrees (:data:`~demdt.model.options.DEFAULT_ANGLE_RANGE`) with
the case's friction. The same numbers ``demdt recommend`` prints for its step and for the rules.

A metric *predicts* the bulk error if one threshold of it separates, over all cases, the rungs whose bulk
result holds (stable, every judged observable within :data:`~demdt.verify.ladder.SIGNIFICANCE` combined
standard errors of the reference) from those that do not (:func:`separation`), and if its size is the size
of the bulk error (:func:`tracking`: the ratio of the largest bulk relative difference to the metric's
error, per rung). Within one case every metric grows with dt, so a rank correlation inside a case cannot
tell metrics apart; the test is across cases, at one threshold.

Runs are cached (``cache_dir``, one ``.npz`` per case, step and simulated time, keyed by the case's
``repr``), so the analysis can be redone without LIGGGHTS; the figures of docs/bulk_error.md come from
``demdt study bulk-error --out docs/bulk_error``.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .. import metrics as M
from ..advisor import recommend
from ..model.options import DEFAULT_ANGLE_RANGE
from ..verify.case import CaseRun
from ..verify.cases import get_case
from ..verify.ladder import SIGNIFICANCE, TC50_RULE, RAYLEIGH_RULE, Ladder, Rung, build_ladder, compare
from ..verify.runner import DEFAULT_TIMEOUT
from ..verify.stats import DEFAULT_STARTUP_FRACTION

PLANS = {
    # case: (factors of demdt's step, whether EDEM's 20 % Rayleigh is run, simulated time in s or None for
    # the case's default); the reference is t_c/50
    "drum": ((0.5, 1.0, 1.5, 2.0, 2.5), True, 6.0),
    "hopper": ((0.5, 1.0, 1.25, 1.5), True, None),
    "bed": ((0.5, 0.6, 0.75, 1.0), True, None),
}
"""The rungs of each case. Drum: up to 2.5x (2x is stable there, with KE_rot 25 % off in ``verify``),
6 s simulated (``verify``'s 2 s x 3: the error bars shrink by sqrt 3 and the blocks outgrow the lifter
period); hopper: to 1.5x (2x loses beads while the silo fills); bed: 0.5-1x around its measured packing
stability limit, 0.75x (docs/packing.md)."""
QUICK_PLANS = {"bed": ((0.5, 1.0), False, None)}
"""``--quick`` (the test): the bed's short run at demdt's step and half of it, against t_c/50."""
JUDGED = {"drum": ("torque", "ke_trans", "ke_rot"), "hopper": ("mass_flow_rate", "ke_trans", "ke_rot"),
          "bed": ("packing_fraction", "coordination")}
"""The observables whose agreement decides 'holds' (the bed's ke_rot is shown by verify, not judged)."""
SEVERE = "severe"
"""The bulk verdict of a rung that did not end ok (unstable, lost beads): worse than any 'differs'."""


@dataclass(frozen=True)
class BulkErrorStudy:
    """rungs : one row per case and rung: the step, its ratio to t_c, to the binary collision's stability
    limit and to the packing's estimated one (:func:`packing_limit`, the bed only), status, verdict,
    ``max_abs_z`` and ``bulk_difference_percent`` (the largest |z| and |relative difference|, %, over the
    judged observables), ``noise_floor_percent`` (SIGNIFICANCE combined standard errors over |reference|
    of the observable with that largest difference, %), and ``err_<metric>`` every metric's error (%);
    observed : one row per rung and observable (``relative_difference`` a fraction);
    separation, tracking : per metric (module doc); settings, timings : what was run."""

    rungs: pd.DataFrame
    observed: pd.DataFrame
    separation: pd.DataFrame
    tracking: pd.DataFrame
    settings: dict
    timings: dict = field(default_factory=dict)

    def tables(self) -> dict:
        return dict(rungs=self.rungs, observed=self.observed, separation=self.separation, tracking=self.tracking)


def _ladder(case, factors, rayleigh: bool, quick: bool, simulated_time) -> Ladder:
    """The study's ladder of ``case``: verify's recommendation and reference, at the study's factors."""
    base = build_ladder(case, quick=False,
                        simulated_time=case.default_time(quick) if simulated_time is None else simulated_time)
    rec = base.recommendation
    rules = {r.name: r.dt_s for r in rec.rules}
    rungs = [Rung(f"{f:g}x", f * rec.dt_s, True, False, f) for f in factors]
    if rayleigh:
        rungs.append(Rung("rayleigh", rules[RAYLEIGH_RULE], True, False, rules[RAYLEIGH_RULE] / rec.dt_s))
    rungs.append(Rung("t_c/50", rules[TC50_RULE], True, True, rules[TC50_RULE] / rec.dt_s))
    return Ladder(tuple(rungs), rec, base.simulated_time, quick)


def _key(case, dt: float, t: float) -> str:
    return hashlib.sha256(f"{case!r}|{dt:.17g}|{t:.17g}".encode()).hexdigest()[:20]


def save_run(path: Path, run: CaseRun) -> None:
    """Write ``run`` to ``path`` (.npz: the arrays, and the rest as JSON)."""
    meta = dict(time_step=run.time_step, status=run.status, message=run.message, n_particles=run.n_particles,
                wall_time_s=run.wall_time_s, scalars=run.scalars, scalar_stderr=run.scalar_stderr,
                series=list(run.series))
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, time=run.time, meta=np.array(json.dumps(meta)),
             **{f"series_{i}": np.asarray(v) for i, v in enumerate(run.series.values())})
    tmp.replace(path)


def load_run(path: Path) -> CaseRun:
    """The run :func:`save_run` wrote."""
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        series = {name: z[f"series_{i}"] for i, name in enumerate(meta.pop("series"))}
        return CaseRun(time=z["time"], series=series, **meta)


def run_case(name: str, plan, quick: bool, cache_dir, jobs: int, progress=None):
    """(case, ladder, {role: CaseRun}) of one case at its ``plan`` (a :data:`PLANS` value), from the cache
    where the run is there."""
    case = get_case(name)
    ladder = _ladder(case, *plan[:2], quick, plan[2])
    cache = None if cache_dir is None else Path(cache_dir)
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)

    def one(rung: Rung) -> CaseRun:
        path = None if cache is None else cache / f"{name}-{_key(case, rung.time_step, ladder.simulated_time)}.npz"
        if path is not None and path.exists():
            return load_run(path)
        run = case.run(rung.time_step, ladder.simulated_time, timeout=DEFAULT_TIMEOUT)
        if path is not None and run.status != "timed-out":
            save_run(path, run)
        if progress is not None:
            progress(f"{name} {rung.role:>8}: dt = {rung.time_step:.4g} s, {run.status}, {run.wall_time_s:.1f} s")
        return run

    todo = sorted(ladder.rungs, key=ladder.steps, reverse=True)
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        runs = dict(zip((r.role for r in todo), pool.map(one, todo)))
    return case, ladder, runs


def _metric_errors(case, ladder: Ladder) -> tuple[list[dict], float]:
    """Every metric's worst error (%) at each rung's step, on the angle axis (module doc), and the
    binary-collision stability limit (s) there (the tangential-rotational mode included)."""
    rec = recommend(case.contacts(), velocity=case.speed_range(), impact_angle=DEFAULT_ANGLE_RANGE,
                    evaluate_steps=[r.time_step for r in ladder.rungs])
    return [e.metric_errors_percent for e in rec.evaluated_steps], rec.stability_limit_s


def packing_limit(case) -> float:
    """The packed bed's stability limit (s) that ``recommend --packing`` estimates for a case that can
    cap its ladder with it (a ``packing_cap`` field, :class:`demdt.verify.bed.BedCase`); NaN otherwise."""
    if not hasattr(case, "packing_cap"):
        return math.nan
    capped = replace(case, packing_cap=True)
    rec = recommend(capped.contacts(), velocity=capped.speed_range(), **capped.law_options())
    return next(lim.dt_s for lim in rec.limits if lim.kind == "packing-stability")


def _rows(name, case, ladder, runs):
    ok = [r for r in runs.values() if r.ok]
    # the observables every ok run has (a run cached before a case gained an observable lacks it)
    names = tuple(n for n in case.observables if all(n in r.series or n in r.scalars for r in ok))
    observed = compare(runs, ladder, names, getattr(case, "startup_fraction", DEFAULT_STARTUP_FRACTION))
    errors, t_stab = _metric_errors(case, ladder)
    t_pack = packing_limit(case)
    t_c = ladder.reference.time_step * 50.0
    rungs, obs = [], []
    for rung, err in zip(ladder.rungs, errors):
        run = runs[rung.role]
        rows = {o.name: o for o in observed.get(rung.role, ())}
        judged = [rows[n] for n in JUDGED[name] if n in rows]
        z = max((abs(o.z) for o in judged if math.isfinite(o.z)), default=math.nan)
        finite = [o for o in judged if math.isfinite(o.relative_difference) and math.isfinite(o.z)]
        top = max(finite, key=lambda o: abs(o.relative_difference), default=None)
        rel = abs(top.relative_difference) if top is not None else math.nan
        # the noise floor of that observable: SIGNIFICANCE combined standard errors over |reference|
        # (sigma_c / |ref| = |relative difference| / |z|)
        noise = SIGNIFICANCE * rel / abs(top.z) if top is not None and top.z != 0 else math.nan
        verdict = ("reference" if rung.reference else SEVERE if not run.ok else
                   "differs" if z > SIGNIFICANCE else "holds")
        rungs.append(dict(case=name, rung=rung.role, dt_s=rung.time_step, dt_over_demdt=rung.fraction_of_recommended,
                          dt_over_tc=rung.time_step / t_c, dt_over_stability=rung.time_step / t_stab,
                          dt_over_packing_limit=rung.time_step / t_pack, status=run.status, message=run.message,
                          wall_time_s=run.wall_time_s, steps=ladder.steps(rung), verdict=verdict, max_abs_z=z,
                          bulk_difference_percent=100.0 * rel, noise_floor_percent=100.0 * noise,
                          largest_difference_in=top.name if top is not None else "",
                          **{f"err_{m}": (np.nan if e is None else e) for m, e in err.items()}))
        for o in rows.values():
            obs.append(dict(case=name, rung=rung.role, dt_s=rung.time_step, observable=o.name,
                            judged=o.name in JUDGED[name], mean=o.mean, stderr=o.stderr, plateau=o.plateau, z=o.z,
                            relative_difference=o.relative_difference))
    return rungs, obs


def separation(rungs: pd.DataFrame) -> pd.DataFrame:
    """Per metric, the threshold of its error (%) that best separates the rungs that hold from those
    that differ or are severe, over all cases: the count of rungs it misclassifies (a rung that holds
    above the threshold, or one that fails at or below it), and that threshold."""
    pts = rungs[rungs.verdict != "reference"]
    bad = pts.verdict.isin(["differs", SEVERE]).to_numpy()
    out = []
    for m in M.METRICS:
        e = pts[f"err_{m}"].to_numpy(float)
        ok = np.isfinite(e)
        if not ok.any():
            out.append(dict(metric=m, misclassified=np.nan, threshold_percent=np.nan, failing_holds="", note="n/a"))
            continue
        cands = np.unique(np.concatenate([[0.0], e[ok]]))
        miss = [int(((e[ok] > c) & ~bad[ok]).sum() + ((e[ok] <= c) & bad[ok]).sum()) for c in cands]
        best = int(np.argmin(miss))
        thr = float(cands[best])
        wrong = pts[ok][((e[ok] > thr) & ~bad[ok]) | ((e[ok] <= thr) & bad[ok])]
        out.append(dict(metric=m, misclassified=miss[best], of=int(ok.sum()), threshold_percent=thr,
                        misclassified_rungs=", ".join(f"{c} {r}" for c, r in zip(wrong.case, wrong.rung)),
                        largest_holding_error=float(e[ok][~bad[ok]].max()) if (~bad[ok]).any() else np.nan,
                        smallest_failing_error=float(e[ok][bad[ok]].min()) if bad[ok].any() else np.nan))
    return pd.DataFrame(out)


def tracking(rungs: pd.DataFrame) -> pd.DataFrame:
    """Per metric, over the rungs that ran ok: the median and range of (largest bulk relative difference,
    ``bulk_difference_percent``) / (metric error in %) — 1 when the binary metric's error is the size of the bulk error."""
    pts = rungs[(rungs.verdict.isin(["holds", "differs"]))]
    out = []
    for m in M.METRICS:
        e = pts[f"err_{m}"].to_numpy(float)
        b = pts.bulk_difference_percent.to_numpy(float)
        ok = np.isfinite(e) & (e > 0) & np.isfinite(b)
        r = b[ok] / e[ok]
        out.append(dict(metric=m, rungs=int(ok.sum()),
                        median_ratio=float(np.median(r)) if ok.any() else np.nan,
                        min_ratio=float(r.min()) if ok.any() else np.nan,
                        max_ratio=float(r.max()) if ok.any() else np.nan))
    return pd.DataFrame(out)


def study(quick: bool = False, cache_dir=None, jobs: int = 1, progress=None) -> BulkErrorStudy:
    """Run the study (module doc); ``cache_dir`` keeps and reuses the LIGGGHTS runs."""
    plans = QUICK_PLANS if quick else PLANS
    t0 = time.perf_counter()
    rungs, obs, timings = [], [], {}
    for name, plan in plans.items():
        t1 = time.perf_counter()
        case, ladder, runs = run_case(name, plan, quick, cache_dir, jobs, progress)
        r, o = _rows(name, case, ladder, runs)
        rungs += r
        obs += o
        timings[f"{name}_s"] = time.perf_counter() - t1
    timings["total_s"] = time.perf_counter() - t0
    rdf = pd.DataFrame(rungs)
    settings = dict(quick=quick, plans={k: dict(factors=list(f), rayleigh=ray, simulated_time_s=t)
                                        for k, (f, ray, t) in plans.items()},
                    significance=SIGNIFICANCE, judged={k: list(v) for k, v in JUDGED.items() if k in plans},
                    impact_angle_range_deg=list(DEFAULT_ANGLE_RANGE), metrics=list(M.METRICS))
    return BulkErrorStudy(rdf, pd.DataFrame(obs), separation(rdf), tracking(rdf), settings, timings)
