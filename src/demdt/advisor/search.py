"""The dt search behind ``demdt.recommend``: the largest time step that keeps the collision error below a target.

For every pair, every speed of the range, every impact angle and every contact phase (the cases
of :mod:`demdt.advisor.cases`), the error of the chosen metrics is *simulated* (``demdt.collide``, the same kernel as everything else) — no fitted
formula. The recommended dt is the largest step such that every step up to it keeps the
error below the target:

1. scan dt upwards on a geometric grid (ratio SCAN_RATIO = 1.02; 1.001 at a fixed phase, where
   alpha(dt) is a saw-tooth) from 1/1000 of the shortest contact time until the worst-case
   error first exceeds the target;
2. refine that interval on a fine grid, then bisect the last safe / first unsafe pair to 0.05 %;
3. re-check every step over the last 15 % below the answer on a 0.1 % grid (re-bracket if one
   fails);
4. verify the answer on 16x as many phases (384 by default) plus a local refinement around the
   worst one; step down by 0.2 % until it holds;
5. cap the answer at the integrator's stability limit for the stiffest contact (with oblique cases
   and friction: also the contact point's tangential-rotational mode).

A set of normal metrics only is scanned on the first angle's cases (the normal motion at theta is
the head-on one at V_n) and verified in step 4 on every case; a tangential metric scans them all.
At the answer and at each rule of thumb every metric's worst error is reported (``MetricReport``,
``RuleResult.metric_errors_percent``), whichever binds.

Both limits, the collision error and the stability limit, are kept in ``Recommendation.limits``
with the pair that sets each and which one binds. Physically identical pairs (the same two bodies,
:func:`demdt.model.contactset.unique_pairs`) are searched once; rows and the binding pair refer
to the pairs given by index.

Validity (:mod:`demdt.model.validity`): the largest dt -> 0 maximum overlap over the pairs at the
top speed, as a fraction of the smaller radius. The continuous solution (``law.continuous``) is
used rather than the overlap simulated at the recommended step because it is the collision itself,
not its discretisation; it exists when no step is safe (an unreachable answer still says whether
the collision is physical), and at a safe step the simulated one differs from it by about the
target error at most (the max-overlap metric bounds exactly that). The overlap grows with speed
for both laws (Hertz ~ v^(4/5), linear ~ v), so the top speed gives the largest.

The answer is within about 1 % of the true largest safe step (the test suite checks that at
1.02 dt some case exceeds the target). Worst case over phase is the default: where contact
begins inside a step is random in a real simulation and alpha(dt) oscillates with it; ``mean``
averages over phases (uniform), a number in [0, 1) fixes it (0 = the paper's set-up).

Metrics: :mod:`demdt.metrics` (the one registry of their definitions and references).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import metrics as M
from ..batch import collide
from ..errors import DemdtInputError, check_choice, check_real
from ..integrators import get_integrator
from ..laws import get_law, hertz
from ..model.contactset import ContactSet, unique_pairs
from ..model.materials import PAPER_STEEL, Material
from ..model.options import (DEFAULT_ANGLES, DEFAULT_METRICS, DEFAULT_SPEED_RANGE,
                             DEFAULT_TARGET_ERROR, MAX_ANGLES, MAX_PHASES, MAX_SPEEDS, parse_angle_range, parse_count,
                             parse_metrics, parse_spin)
from ..model.pair import Pair
from ..model.validity import (OVERLAP_UNRELIABLE_RATIO, contact_validity, envelope_speed, overlap_ratio,
                              with_envelope_speed)
from ..model.vocab import METRICS, PHASE_MODES
from . import rules
from .cases import Evaluator, reduce_worst
from .packing import PackingLoad, apply_packing_cap
from .result import Binding, Limit, MetricReport, PairResult, Recommendation, RuleResult

SCAN_START_FRACTION = 1e-3
VERIFY_SPAN, VERIFY_POINTS = 0.15, 151  # prefix check over the last 15 % below the answer, ~0.1 % spacing
SCAN_STOP_FRACTION = 4.0
FINE_POINTS = 10
BISECT_TOLERANCE = 5e-4


def recommend(pairs: ContactSet | list[Pair] | Pair | None = None, *, material: Material | None = None, radius=0.03,
              wall: bool = False, wall_material: Material | None = None, velocity=DEFAULT_SPEED_RANGE,
              law: str = "hertz-mindlin", stiffness=None, stiffness_rule: str = "liggghts",
              characteristic_velocity=None, integrator: str = "velocity-verlet", no_tension: bool = False,
              tangential_damping: bool = True, tangential_stiffness_ratio=None,
              damping: str = "formula", target_error: float = DEFAULT_TARGET_ERROR, phase="worst",
              metric: str | list = DEFAULT_METRICS, speeds: int = 5, phases: int = 24,
              impact_angle=0.0, angles: int = DEFAULT_ANGLES, spin_a: float = 0.0, spin_b: float = 0.0,
              rules_table: bool = True, packing_depth=None, static_overlap=None,
              coordination=None, evaluate_steps=()) -> Recommendation:
    """The largest safe DEM time step (s) for a set of pairs, a speed range and an error target.

    pairs : a :class:`~demdt.model.contactset.ContactSet` (the rows are its contacts, under their
        labels), a Pair or a list of Pairs; or build them from ``material`` and ``radius`` (a float or
        a list: every combination of classes, like-like included) plus a wall of ``wall_material``
        for each class if ``wall`` (:meth:`ContactSet.of_sizes`, in its contact order). Physically
        identical pairs are simulated once.
    velocity : (v_min, v_max) approach speeds (m/s) or one speed.
    target_error : admissible error as a fraction (0.05 = 5 %, the paper's alpha of eq 20).
    phase : ``worst`` (default), ``mean`` or a fixed phase in [0, 1).
    metric : one of METRICS or a list (a comma-separated string): the step keeps each below the
        target; the error of every metric at the step and at each rule of thumb is reported anyway.
    speeds, phases : grid sizes over the speed range and the phase.
    impact_angle : (lo, hi) degrees from the normal in [0, 90), or one angle; ``velocity`` is then
        the impact speed |V| (V_n = |V| cos theta, u = |V| sin theta); ``angles`` evenly spaced over
        it (1 if lo = hi). 0 alone (the default here) is the head-on search that ``check``,
        ``validate --recommended`` and the paper study build on; ``demdt recommend`` and a TOML
        ``[run]`` take :data:`~demdt.model.options.DEFAULT_ANGLE_RANGE` (0-80 degrees) through
        :class:`~demdt.model.options.RunOptions`. spin_a, spin_b : initial spins about +z
        (rad/s; spin_b only for sphere pairs). Friction: each pair's (:attr:`demdt.Pair.friction`).
    tangential_damping, tangential_stiffness_ratio : the tangential law's options of
        :func:`demdt.collide` (LIGGGHTS ``tangential_damping``; the linear law's k_t/k_n, default 2/7;
        ``demdt check`` passes a script's).
    Law and integrator options as in :func:`demdt.collide`; for the linear law's ``liggghts``
    stiffness rule, ``characteristic_velocity`` defaults to v_max (what a LIGGGHTS user would set).
    packing_depth (m) or static_overlap (m), and coordination: cap the step at a packed bed's stability
    limit (:mod:`demdt.advisor.packing`).
    evaluate_steps : further steps (s) to evaluate on the same cases, like the rules of thumb: each
        comes back in ``Recommendation.evaluated_steps`` (a :class:`RuleResult` named ``dt = ...``)
        with every metric's worst error there (what ``demdt study bulk-error`` reads at each rung).
    """
    packing = PackingLoad.from_values(packing_depth, static_overlap, coordination)
    extra_dts = [check_real("evaluate_steps", x, low=0.0) for x in np.atleast_1d(np.asarray(evaluate_steps, object))]
    lawobj = get_law(law)
    integ = get_integrator(integrator)
    metric_names = tuple(parse_metrics(metric, "metric").split(","))
    metric = ",".join(metric_names)
    a_lo, a_hi = parse_angle_range(impact_angle, "impact_angle")
    n_angles = 1 if a_lo == a_hi else parse_count(angles, "angles", 1, MAX_ANGLES)
    angle_values = np.linspace(a_lo, a_hi, n_angles) if n_angles > 1 else np.array([a_hi])
    spins = (parse_spin(spin_a, "spin_a"), parse_spin(spin_b, "spin_b"))
    target_fraction = check_real("target_error", target_error, low=0.0, high=1.0, high_open=True)
    target = 100.0 * target_fraction
    v_lo, v_hi = speed_range(velocity)
    n_speeds = parse_count(speeds, "speeds", 1, MAX_SPEEDS)
    n_phases = parse_count(phases, "phases", 1, MAX_PHASES)
    if not isinstance(no_tension, (bool, np.bool_)):
        raise DemdtInputError("no_tension", no_tension, "expected True or False")
    if isinstance(phase, str):
        check_choice("phase", phase, PHASE_MODES)
        phase_values = np.arange(n_phases) / n_phases
    else:
        phase_values = np.array([check_real("phase", phase, low=0.0, low_open=False, high=1.0, high_open=True)])
    if pairs is None:
        pairs = ContactSet.of_sizes(PAPER_STEEL if material is None else material,
                                    [radius] if np.ndim(radius) == 0 else list(radius), wall_material, wall=wall)
    if isinstance(pairs, ContactSet):
        pair_list, labels = pairs.pairs(), pairs.labels()
    else:
        pair_list = [pairs] if isinstance(pairs, Pair) else list(pairs)
        if not pair_list or not all(isinstance(p, Pair) for p in pair_list):
            raise DemdtInputError("pairs", pairs, "expected a demdt.Pair or a non-empty list of them")
        labels = [p.label for p in pair_list]
    if characteristic_velocity is None and lawobj.speed_dependent_constants(stiffness, stiffness_rule):
        characteristic_velocity = v_hi
    speed_values = np.geomspace(v_lo, v_hi, n_speeds) if n_speeds > 1 and v_hi > v_lo else np.array([v_hi])
    opts = dict(law=lawobj.name, stiffness=stiffness, stiffness_rule=stiffness_rule,
                characteristic_velocity=characteristic_velocity, integrator=integ.name, no_tension=bool(no_tension),
                damping=damping)
    if not tangential_damping or tangential_stiffness_ratio is not None:  # the defaults stay out of opts
        opts.update(tangential_damping=bool(tangential_damping), tangential_stiffness_ratio=tangential_stiffness_ratio)

    distinct, which = unique_pairs(pair_list)  # which[i]: the distinct pair of row i
    evaluators = [Evaluator(p, lawobj, opts, speed_values, angle_values, spins, phase_values, phase, metric_names)
                  for p in distinct]
    for name in metric_names:
        if not any(ev.applicable(name) for ev in evaluators):
            raise DemdtInputError("metric", name, f"not applicable to any case here ({M.METRICS[name].not_applicable}"
                                  "): give impact angles > 0 (with friction > 0) or an initial spin, or another "
                                  "metric")
    found = [_search(ev, target) for ev in evaluators]
    # stability of lasting contacts: the integrator's limit for the stiffest contact of each pair
    stab = [ev.stability_limit(integ.name, v_hi) for ev in evaluators]
    # validity: the dt -> 0 maximum overlap of each pair at the top speed (the largest of the range)
    ratios = [overlap_ratio(ev.law.continuous(ev.pair, ev.constants, v_hi).max_overlap, ev.pair) for ev in evaluators]
    rows = range(len(pair_list))
    # the collision-error limit: unreachable pairs bind first (dt NaN), then the smallest safe step
    i_err = min(rows, key=lambda i: (found[which[i]].ok, found[which[i]].dt))
    i_stab = min(rows, key=lambda i: stab[which[i]])
    err_lim, t_stab = found[which[i_err]], stab[which[i_stab]]
    status = "ok" if all(f.ok for f in found) else "unreachable"
    stability_binds = status == "ok" and not err_lim.dt < t_stab
    notes = []
    if stability_binds and not t_stab > 0.0:
        status = "unreachable"
        notes.append(f"{integ.name} is unstable for every step without damping (e = 1): its stability limit "
                     "is 0; use a symplectic integrator or e < 1")
    i_b = i_stab if stability_binds else i_err
    ev = evaluators[which[i_b]]
    p = ev.pair
    v_b, a_b, ph_b = (v_hi, 0.0, 0.0) if stability_binds else (err_lim.velocity, err_lim.angle, err_lim.phase)
    reports = []
    if status == "ok":
        dt = t_stab * (1.0 - 1e-6) if stability_binds else err_lim.dt
        # the error every pair makes at the recommended step (the binding pair's is usually the largest)
        at_dt = [e.robust_error(dt) for e in evaluators]
        err_at_dt = max(x[0] for x in at_dt)
        if stability_binds:  # speed, angle and phase of the pair whose stability limit binds
            _, c_b, ph_b = at_dt[which[i_b]]
            v_b, a_b = ev.case(c_b)
        reports = _metric_reports(evaluators, which, labels, dt, metric_names, target)
    else:
        dt = err_at_dt = math.nan
    vn_b = v_b * math.cos(math.radians(a_b)) if a_b else v_b  # the binding case's normal speed
    t_contact = lawobj.contact_time(p, ev.constants, vn_b)
    t_hertz = _hertz_time(p, vn_b)
    t_eq17 = rules.paper_eq17_time(p, vn_b)
    in_set = [r for r in reports if r.in_metric_set and r.error_percent is not None]
    binding_metric = ("stability" if stability_binds else
                      max(in_set, key=lambda r: r.error_percent).metric if len(metric_names) > 1 and in_set
                      else metric_names[0])
    validity = contact_validity([ratios[which[i]] for i in rows], labels, i_b if status == "ok" else None,
                                f" at {v_hi:g} m/s")
    if validity.status == "unreliable":
        validity = with_envelope_speed(validity, min(
            envelope_speed(lambda v, e=e: e.law.continuous(e.pair, e.constants, v).max_overlap, e.pair, v_hi)
            for e, r in zip(evaluators, ratios) if not r <= OVERLAP_UNRELIABLE_RATIO))
    binding = Binding(i_b, labels[i_b], v_b, ph_b, binding_metric, a_b)
    limits = (Limit("collision-error", metric, err_lim.dt, i_err, labels[i_err], not stability_binds,
                    f"largest step keeping the {metric} error below {target:g} %, smallest over the pairs"),
              Limit("stability", "stability", t_stab, i_stab, labels[i_stab], stability_binds,
                    f"{integ.name} stability limit of the stiffest contact (a lasting contact would grow "
                    "without bound above it), smallest over the pairs"))
    if status == "ok":
        message = (f"largest step keeping the {metric} error below {target:g} % for {len(pair_list)} pair(s), "
                   f"{len(speed_values)} speed(s) in {v_lo:g}-{v_hi:g} m/s, {_angle_text(angle_values)} and "
                   f"{_phase_text(phase, phase_values)}")
        if stability_binds:
            message += (f"; capped at the {integ.name} stability limit {t_stab:.3g} s (a lasting contact "
                        f"would grow without bound above it; the collision error alone allowed {err_lim.dt:.3g} s)")
    else:
        message = "; ".join(list(dict.fromkeys(f"{labels[i]}: {found[which[i]].message}" for i in rows
                                               if not found[which[i]].ok)) + notes)
    ev0 = evaluators[0]
    method = (f"direct simulation ({integ.name}, {lawobj.name}); scan x{ev0.scan_ratio} from "
              f"{SCAN_START_FRACTION:g} of the shortest contact time, fine grid over the first unsafe interval, "
              f"bisection to {BISECT_TOLERANCE * 100:g} %, prefix re-check on a 0.1 % grid over the last "
              f"{VERIFY_SPAN * 100:g} % below the answer, then checked on {ev0.dense_phases.size} phases plus a "
              f"local refinement around the worst ones; error = "
              f"{'worst' if phase == 'worst' else 'mean' if phase == 'mean' else 'fixed-phase'} over phase, "
              f"worst over {len(speed_values)} speeds, {len(angle_values)} impact angle(s) and {len(pair_list)} "
              f"pair(s) ({len(distinct)} distinct); "
              f"capped at the integrator's stability limit; validity from the dt -> 0 maximum overlap at "
              f"{v_hi:g} m/s")
    pair_rows = [_pair_row(i, labels[i], evaluators[which[i]], found[which[i]], stab[which[i]], ratios[which[i]])
                 for i in rows]
    rule_rows = _rules(evaluators, lawobj, dt, v_hi, target, bool(reports)) if rules_table else []
    extra_rows = [_evaluated(evaluators, x, dt) for x in extra_dts]
    rec = Recommendation(
        dt_s=dt, status=status, message=message, predicted_error_percent=err_at_dt, target_error_percent=target,
        metric=metric, binding=binding, limits=limits, validity=validity,
        fraction_of_rayleigh=dt / p.rayleigh_time, fraction_of_contact_time=dt / t_contact,
        fraction_of_hertz_time=dt / t_hertz, fraction_of_paper_eq17_time=dt / t_eq17,
        rayleigh_time_s=p.rayleigh_time, contact_time_s=t_contact, hertz_time_s=t_hertz,
        stability_limit_s=t_stab, steps_per_simulated_second=1.0 / dt if dt > 0 else math.nan, method=method,
        law=lawobj.name, integrator=integ.name, no_tension=bool(no_tension), damping=damping,
        phase=str(phase), velocity_range_m_s=(v_lo, v_hi), pairs=pair_rows, rules=rule_rows,
        metrics=metric_names, impact_angle_range_deg=(a_lo, a_hi), impact_angles_deg=tuple(map(float, angle_values)),
        spins_rad_s=spins, metric_errors=reports, evaluated_steps=extra_rows)
    if packing is None:
        return rec
    capped = apply_packing_cap(rec, packing, evaluators, list(which))
    if capped.status == "ok" and capped.dt_s != rec.dt_s:  # every metric at the capped step
        capped = replace(capped, metric_errors=_metric_reports(evaluators, which, labels, capped.dt_s,
                                                               metric_names, target))
    return capped


def _pair_row(index, label, ev, found, t_stab, ratio) -> PairResult:
    vn = found.velocity * math.cos(math.radians(found.angle)) if found.angle else found.velocity
    return PairResult(label, found.dt, found.velocity, found.phase, found.error, ev.pair.rayleigh_time,
                      ev.law.contact_time(ev.pair, ev.constants, vn), _hertz_time(ev.pair, vn),
                      found.status, index, t_stab, ratio, found.angle)


def _metric_reports(evaluators, which, labels, dt, metric_set, target) -> list[MetricReport]:
    """Every metric's worst error at ``dt`` over the pairs, cases and dense phases (with the case where
    it is worst), or not applicable; the metrics of the set are held to the target."""
    per_pair = [ev.metric_errors([dt], ev.dense_phases) for ev in evaluators]
    out = []
    for name in M.METRICS:
        best, reasons = None, set()
        for k, (ev, errs) in enumerate(zip(evaluators, per_pair)):
            err = errs[name]
            reasons.add(err.reason)
            if not np.any(err.applicable):
                continue
            e, c, ph = reduce_worst(M.worst(err), ev.dense_phases, ev.phase_mode)
            if best is None or e[0] > best[0]:
                best = (float(e[0]), k, int(c[0]), float(ph[0]))
        if best is None:
            out.append(MetricReport(name, None, name in metric_set, False, math.nan, math.nan, math.nan, -1, "",
                                    "not applicable: " + "; ".join(sorted(r for r in reasons if r))))
            continue
        e, k, c, ph = best
        v, a = evaluators[k].case(c)
        row = which.index(k)
        out.append(MetricReport(name, e, name in metric_set, name in metric_set and e < target, v, a, ph, row,
                                labels[row]))
    return out


# --------------------------------------------------------------------------------- internals
@dataclass(frozen=True)
class _PairSearch:
    """The safe step of one pair: dt (s, NaN if unreachable), its error (%), the binding impact speed
    (m/s), phase and impact angle (degrees); ``message`` says why a step is unreachable."""

    dt: float
    error: float
    velocity: float
    phase: float
    status: str
    message: str = ""
    angle: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _search(ev: Evaluator, target: float) -> _PairSearch:
    t_min = float(ev.contact_times.min())
    ratio = ev.scan_ratio
    grid = t_min * SCAN_START_FRACTION * ratio ** np.arange(
        int(math.ceil(math.log(SCAN_STOP_FRACTION / SCAN_START_FRACTION) / math.log(ratio))) + 1)
    err, _, _ = ev.errors(grid)
    bad = np.nonzero(~(err < target))[0]
    if len(bad) and bad[0] == 0:
        return _unreachable(ev, target, grid[0], err[0])
    if not len(bad):
        return _finish(ev, grid[-1], target)  # the error stays below target up to SCAN_STOP_FRACTION t_c
    lo, hi = _bracket(ev, target, grid[bad[0] - 1], grid[bad[0]])
    # prefix check: a saw-tooth alpha(dt) can hide a narrow unsafe window just below the answer
    for _ in range(20):
        below = lo * np.geomspace(1.0 - VERIFY_SPAN, 1.0, VERIFY_POINTS)[:-1]
        verr, _, _ = ev.errors(below)
        vbad = np.nonzero(~(verr < target))[0]
        if not len(vbad):
            break
        k = vbad[0]
        lo, hi = _bracket(ev, target, below[k - 1] if k > 0 else below[0] * (1.0 - VERIFY_SPAN), below[k])
    return _finish(ev, lo, target)


def _bracket(ev, target, lo, hi):
    """Fine grid over (lo, hi) (lo safe, hi not), then bisection of the first unsafe point to tolerance."""
    fine = np.geomspace(lo, hi, FINE_POINTS + 2)[1:-1]
    ferr, _, _ = ev.errors(fine)
    fbad = np.nonzero(~(ferr < target))[0]
    if len(fbad):
        hi = fine[fbad[0]]
        lo = fine[fbad[0] - 1] if fbad[0] > 0 else lo
    else:
        lo = fine[-1]
    while hi / lo - 1.0 > BISECT_TOLERANCE:
        mid = math.sqrt(lo * hi)
        e_mid, _, _ = ev.errors([mid])
        if e_mid[0] < target:
            lo = mid
        else:
            hi = mid
    return lo, hi


def _finish(ev, dt, target) -> _PairSearch:
    """Verify dt on the dense phases; step down by 0.2 % until it holds."""
    for _ in range(500):
        e, c, ph = ev.robust_error(dt)
        if e < target:
            break
        dt /= 1.002
    v, a = ev.case(c)
    return _PairSearch(float(dt), e, v, ph, "ok", angle=a)


def _unreachable(ev, target, dt, err) -> _PairSearch:
    """Why no step reaches the target: the law's own bias, a target below the scanned range, or
    collisions that do not end cleanly even at the smallest step tried (dt, s)."""
    v_top = float(ev.speeds[-1])
    if math.isfinite(err):
        cont = ev.law.continuous(ev.pair, ev.constants, v_top)
        bias = 100.0 * abs(cont.restitution - ev.pair.restitution) / ev.pair.restitution
        hint = (f"the law itself misses e by {bias:.3g} % at dt -> 0 (use damping='calibrated')"
                if "restitution" in ev.metrics and bias >= target else
                "the target is below what this step range reaches")
        return _PairSearch(math.nan, float(err), v_top, 0.0, "unreachable",
                           f"error {err:.3g} % already at dt={dt:.3g} s; {hint}")
    res = ev.collisions([dt], tangential=ev.oblique and any(M.METRICS[n].kind == M.TANGENTIAL_KIND
                                                            for n in ev.metrics))
    k = np.unravel_index(int(np.argmin(res.ok)), res.shape)  # the first case that did not end cleanly
    v_bad = float(res.velocity[k])  # its normal speed
    overlap = ev.law.continuous(ev.pair, ev.constants, v_bad).max_overlap
    centres = ev.pair.radius_a + (0.0 if ev.pair.is_wall else ev.pair.radius_b)
    why = (f"the collision at {v_bad:g} m/s ends '{res.status[k]}' already at dt={dt:.3g} s (1/1000 of the contact "
           f"time); its dt -> 0 maximum overlap would be {overlap:.3g} m = {overlap_ratio(overlap, ev.pair):.3g} x the "
           "smaller radius")
    if overlap >= centres:
        why += (", more than the distance between the centres: the bodies would pass through each other, so no "
                "time step resolves it (the speed is far beyond what a contact law describes)")
    v_imp, a_bad = ev.case(k[1])
    return _PairSearch(math.nan, math.inf, v_imp, float(ev.phases[k[2]]), "unreachable", why, a_bad)


def _hertz_time(p: Pair, v: float) -> float:
    return hertz.contact_time(p.effective_mass, hertz.hertz_coefficient(p.effective_youngs_modulus,
                                                                        p.effective_radius), v)


def _rules(evaluators, lawobj, dt_rec, v_hi, target, every_metric=True):
    """The common rules for the same case, each with its simulated worst-case error of the metric set
    and (``every_metric``) of every metric (None where not applicable)."""
    t_r = min(ev.pair.rayleigh_time for ev in evaluators)
    t_c = min(float(ev.contact_times.min()) for ev in evaluators)
    # eqs 22, 23 take one sphere: each pair's smaller sphere (rules module doc), strictest pair
    singles = [ev.pair.smaller_sphere() for ev in evaluators]
    eq22 = min(rules.paper_eq22_dt(m, r, target) for m, r in singles)
    eq23 = min(rules.paper_eq23_dt(m, r, v_hi, target) for m, r in singles)
    candidates = [
        ("EDEM 20 % Rayleigh", rules.EDEM_RAYLEIGH_FRACTION * t_r, "0.2 T_R (eq 12)"),
        ("t_c/50 (MercuryDPM, MFiX)", rules.MERCURY_FRACTION * t_c, f"t_c of the {lawobj.name} law at {v_hi:g} m/s"),
        ("t_c/15 (paper's empirical, upper)", rules.EMPIRICAL_FRACTIONS[0] * t_c, "paper ref. 45"),
        ("t_c/30 (paper's empirical, lower)", rules.EMPIRICAL_FRACTIONS[1] * t_c, "paper ref. 45"),
        ("paper eq 22 (linear fit)", eq22, "fitted for the linear law"),
        ("paper eq 23 (Hertz fit)", eq23, f"fitted for Hertz-Mindlin, V = {v_hi:g} m/s"),
    ]
    out = []
    metric_set = evaluators[0].metrics
    for name, dt, note in candidates:
        if every_metric:  # every metric over every case; the set's worst is the rule's error
            each = _every_metric(evaluators, dt)
            worst = max((each[m] for m in metric_set if each[m] is not None), default=math.nan)
        else:
            each = {}
            worst = float(max(ev.errors([dt], cases=np.arange(len(ev.case_angle)))[0][0] for ev in evaluators))
        out.append(RuleResult(name, float(dt), worst, float(dt / dt_rec) if dt_rec == dt_rec else math.nan, note,
                              each))
    return out


def _evaluated(evaluators, dt, dt_rec) -> RuleResult:
    """A given step evaluated like a rule of thumb: every metric's worst error, the set's worst."""
    each = _every_metric(evaluators, dt)
    worst = max((each[m] for m in evaluators[0].metrics if each[m] is not None), default=math.nan)
    return RuleResult(f"dt = {dt:.4g} s", float(dt), worst, float(dt / dt_rec) if dt_rec == dt_rec else math.nan,
                      "a given step (evaluate_steps)", each)


def _every_metric(evaluators, dt) -> dict:
    """{metric: worst error (%) at dt over the pairs, cases and phases, None if not applicable}."""
    out: dict = {name: None for name in M.METRICS}
    for ev in evaluators:
        for name, err in ev.metric_errors([dt]).items():
            if np.any(err.applicable):
                e = float(reduce_worst(M.worst(err), ev.phases, ev.phase_mode)[0][0])
                out[name] = e if out[name] is None else max(out[name], e)
    return out


def _angle_text(values):
    if len(values) == 1:
        return "impact angle " + (f"{float(values[0]):g} deg" if values[0] else "0 (head-on)")
    return f"{len(values)} impact angles in {float(values[0]):g}-{float(values[-1]):g} deg"


def speed_range(velocity) -> tuple[float, float]:
    """(v_min, v_max) in m/s from one speed or a pair, validated (v > 0, v_min <= v_max)."""
    if isinstance(velocity, (int, float, np.floating)) and not isinstance(velocity, bool):
        v = check_real("velocity", velocity, low=0.0)
        return v, v
    try:
        lo, hi = velocity
    except (TypeError, ValueError):
        raise DemdtInputError("velocity", velocity, "expected a speed (m/s) or a (v_min, v_max) pair") from None
    lo = check_real("velocity", lo, low=0.0)
    hi = check_real("velocity", hi, low=0.0)
    if hi < lo:
        raise DemdtInputError("velocity", (lo, hi), "v_min must not exceed v_max")
    return lo, hi


def _phase_text(phase, values):
    if isinstance(phase, str):
        return f"the {phase} of {len(values)} contact phases"
    return f"contact phase {float(values[0]):g}"
