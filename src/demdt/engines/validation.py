"""Cross-check demdt's collision against a real engine: the two procedures behind ``demdt validate``.

:func:`validate` runs the same head-on collision in demdt (:func:`demdt.collide`) and in the
engine for each time step dt = fraction x contact time, and returns a table of typed rows with
both coefficients of restitution, both errors alpha (paper eq 20) and their relative difference.

:func:`validate_recommended` asks :func:`demdt.recommend` for the largest safe step of a case,
then runs the engine at that step on the binding pair for several speeds across the range and
several contact phases (gap = phase v dt), and checks that the engine's alpha stays under the
target and that its e equals demdt's prediction (default 1e-9 relative).

demdt runs with the engine's own integrator and damping (its :class:`~demdt.engines.base.EngineTraits`).
The rows and reports are in :mod:`demdt.engines.reports`; the CLI in :mod:`demdt.engines.validate`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import DemdtInputError, check_real
from ..laws import get_law
from ..model.options import DEFAULT_SPEED_RANGE, DEFAULT_TARGET_ERROR, parse_count
from ..model.pair import Pair
from . import get_engine
from .base import Engine, make_setup
from .reports import RecommendedRow, RecommendedValidationReport, ValidationReport, ValidationRow

DEFAULT_FRACTIONS = (0.1, 0.02, 0.002)
DEFAULT_TOLERANCE = 1e-6
DEFAULT_VELOCITY = 0.5
RECOMMENDED_TOLERANCE = 1e-9
DEFAULT_SPEEDS = 5
DEFAULT_PHASES = 8
DEFAULT_TIMEOUT_S = 300.0
MAX_SPEEDS = 50
MAX_PHASES = 96


def _alpha(e: float, target: float) -> float:
    return 100.0 * abs(e - target) / target if math.isfinite(e) else math.nan


def _installed(engine: Engine | str) -> Engine:
    eng = get_engine(engine) if isinstance(engine, str) else engine
    if not eng.is_installed():
        raise DemdtInputError("engine", eng.name, f"{eng.name} is not installed; install with: {eng.install_hint}")
    return eng


def engine_stiffness(engine: Engine, pair: Pair, law: str, stiffness: float | None, stiffness_rule: str,
                     no_tension: bool = False) -> float | None:
    """The linear stiffness K (N/m) to hand the engine for ``pair``.

    The given ``stiffness``; else None where the adapter applies ``stiffness_rule`` itself
    (``engine.traits.stiffness_rules``); else that rule's K for this pair (:mod:`demdt.laws`).
    """
    lawobj = get_law(law)
    if not lawobj.takes_stiffness or stiffness is not None or stiffness_rule in engine.traits.stiffness_rules:
        return stiffness
    return lawobj.constants(pair, no_tension=bool(no_tension), damping=engine.traits.damping,
                            stiffness_rule=stiffness_rule).stiffness


def validate(engine: Engine | str, pair: Pair, law: str, velocity: float,
             fractions=DEFAULT_FRACTIONS, *, dt_basis: str = "contact", stiffness: float | None = None,
             stiffness_rule: str = "liggghts", characteristic_velocity: float | None = None,
             no_tension: bool = False, initial_gap: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
             timeout: float = DEFAULT_TIMEOUT_S, backend: str = "numba") -> ValidationReport:
    """Run one collision at dt = fraction x (contact time of ``dt_basis``) in demdt and the engine.

    ``initial_gap`` None means 0, except where the engine's wall counts exact touching as contact
    (:class:`~demdt.engines.base.TouchingContact`): there the gap is its ``off_grid_phase`` x v x dt.
    A ``stiffness_rule`` the adapter does not apply itself reaches both sides as an explicit K
    (:func:`engine_stiffness`). Returns a :class:`ValidationReport`; its rows keep the order of
    ``fractions``. Raises DemdtInputError for bad input or a missing engine.
    """
    from ..batch import collide  # noqa: PLC0415 (keeps `import demdt.engines` light)

    eng = _installed(engine)
    law = get_law(law).name
    v = check_real("velocity", velocity, low=0.0)
    tol = check_real("tolerance", tolerance, low=0.0)
    fr = np.atleast_1d(np.asarray(fractions, dtype=float))
    if fr.ndim != 1 or fr.size == 0 or not np.all(np.isfinite(fr)) or np.any(fr <= 0):
        raise DemdtInputError("fractions", fractions, "expected one or more positive fractions")
    stiffness = engine_stiffness(eng, pair, law, stiffness, stiffness_rule, no_tension)
    common = dict(pair=pair, velocity=v, law=law, no_tension=no_tension, integrator=eng.traits.integrator,
                  damping=eng.traits.damping, backend=backend)
    if stiffness is not None:
        common["stiffness"] = stiffness
    if characteristic_velocity is not None:
        common["characteristic_velocity"] = characteristic_velocity
    dts = np.asarray(collide(dt_fraction=fr, dt_basis=dt_basis, **common).dt, dtype=float).reshape(fr.shape)
    touching = eng.wall_touching(pair, law)
    if initial_gap is not None:
        gaps = np.full(fr.shape, check_real("initial_gap", initial_gap, low=0.0, low_open=False))
    elif touching is not None:
        gaps = touching.off_grid_phase * v * dts
    else:
        gaps = np.zeros(fr.shape)
    t0 = time.perf_counter()
    ours = collide(dt=dts, initial_gap=gaps, **common)
    t_demdt = (time.perf_counter() - t0) / fr.size
    setups = [make_setup(pair, law, v, float(dt), stiffness=stiffness,
                         characteristic_velocity=characteristic_velocity, no_tension=no_tension,
                         initial_gap=float(g)) for dt, g in zip(dts, gaps)]
    theirs = eng.run_setups(setups, timeout=timeout)
    e_target = pair.restitution
    e_ours = np.asarray(ours.restitution, dtype=float).reshape(-1)
    st_ours = np.asarray(ours.status).reshape(-1)
    steps_ours = np.asarray(ours.steps).reshape(-1)
    rows = []
    for i, res in enumerate(theirs):
        ed, ee = float(e_ours[i]), res.restitution
        status, msg = res.status, res.message
        if status == "ok" and str(st_ours[i]) != "ok":
            status, msg = "demdt_" + str(st_ours[i]), ours.message((i,))
        rel = abs(ee - ed) / abs(ed) if (status == "ok" and ed != 0) else math.nan
        rows.append(ValidationRow(
            fraction=float(fr[i]), dt=float(dts[i]), initial_gap=float(gaps[i]), e_engine=ee, e_demdt=ed,
            alpha_engine=_alpha(ee, e_target), alpha_demdt=_alpha(ed, e_target), rel_diff=rel,
            steps_engine=res.steps, steps_demdt=int(steps_ours[i]),
            wall_time_engine_s=res.wall_time_s, loop_time_engine_s=res.loop_time_s,
            wall_time_demdt_s=t_demdt, status=status, message=msg))
    case = dict(pair=pair.label, is_wall=pair.is_wall, radius_a=pair.radius_a, radius_b=pair.radius_b,
                restitution=e_target, velocity=v, dt_basis=dt_basis, stiffness=setups[0].stiffness,
                characteristic_velocity=setups[0].characteristic_velocity if get_law(law).takes_stiffness else None,
                no_tension=bool(no_tension), integrator=eng.traits.integrator, damping=eng.traits.damping)
    return ValidationReport(engine=eng.name, engine_version=eng.version(), law=law, case=case,
                            tolerance=tol, rows=rows)


def validate_recommended(engine: Engine | str, pairs: Pair | list, *, velocity=DEFAULT_SPEED_RANGE,
                         target_error: float = DEFAULT_TARGET_ERROR, law: str = "hertz-mindlin",
                         stiffness: float | None = None, stiffness_rule: str = "liggghts",
                         characteristic_velocity: float | None = None, no_tension: bool = False,
                         speeds: int = DEFAULT_SPEEDS, phases: int = DEFAULT_PHASES,
                         tolerance: float = RECOMMENDED_TOLERANCE, timeout: float = DEFAULT_TIMEOUT_S,
                         backend: str = "numba") -> RecommendedValidationReport:
    """Check :func:`demdt.recommend`'s step in a real engine.

    Runs ``recommend(pairs, velocity=..., target_error=..., law options)`` with the engine's
    integrator and damping (exactly what ``demdt recommend`` runs for the same flags), then the
    binding pair at the recommended dt for ``speeds`` speeds spread geometrically over the range
    plus the binding speed, times ``phases`` contact phases k/phases plus the binding phase, in
    demdt and in the engine (one batch). The law options are resolved the way recommend() does
    (the liggghts stiffness rule at v_max by default); a rule the adapter does not apply itself
    (rayleigh) reaches the engine as an explicit K. Where the engine's wall counts exact touching
    as contact, phase 0 is run at the quirk's ``touch_phase`` on both sides (the row says so).
    Raises DemdtInputError for bad input or a missing engine.
    """
    from ..advisor import recommend  # noqa: PLC0415
    from ..batch import collide  # noqa: PLC0415

    eng = _installed(engine)
    lawobj = get_law(law)
    lawname = lawobj.name
    n_speeds = parse_count(speeds, "speeds", 1, MAX_SPEEDS)
    n_phases = parse_count(phases, "phases", 1, MAX_PHASES)
    tol = check_real("tolerance", tolerance, low=0.0)
    timeout = check_real("timeout", timeout, low=0.0)
    pair_list = [pairs] if isinstance(pairs, Pair) else list(pairs)
    law_kw = dict(law=lawname, stiffness=stiffness, stiffness_rule=stiffness_rule,
                  characteristic_velocity=characteristic_velocity, integrator=eng.traits.integrator,
                  no_tension=bool(no_tension), damping=eng.traits.damping)
    t0 = time.perf_counter()
    rec = recommend(pair_list, velocity=velocity, target_error=target_error, rules_table=False, **law_kw)
    t_rec = time.perf_counter() - t0
    target = rec.target_error_percent
    v_lo, v_hi = rec.velocity_range_m_s
    summary = dict(dt_s=rec.dt_s, status=rec.status, message=rec.message,
                   predicted_error_percent=rec.predicted_error_percent, target_error_percent=target,
                   binding_pair=rec.binding_pair, binding_velocity_m_s=rec.binding_velocity_m_s,
                   binding_phase=rec.binding_phase, fraction_of_contact_time=rec.fraction_of_contact_time,
                   fraction_of_rayleigh=rec.fraction_of_rayleigh, contact_time_s=rec.contact_time_s,
                   velocity_range_m_s=[v_lo, v_hi], pairs=len(rec.pairs), integrator=rec.integrator,
                   damping=rec.damping)
    case = dict(pairs=[p.label for p in pair_list], no_tension=bool(no_tension), stiffness=stiffness,
                stiffness_rule=stiffness_rule if lawobj.takes_stiffness and stiffness is None else None,
                characteristic_velocity=characteristic_velocity, speeds=n_speeds, phases=n_phases,
                integrator=eng.traits.integrator, damping=eng.traits.damping)
    if rec.status != "ok" or not math.isfinite(rec.dt_s):
        return RecommendedValidationReport(eng.name, eng.version(), lawname, case, summary, target, tol,
                                           wall_time_recommend_s=t_rec)
    pair = pair_list[rec.binding.pair_index]
    # recommend()'s predicted error is the binding row's own error when the collision error binds
    check_binding = rec.binding_metric == "restitution"
    dt = rec.dt_s
    grid_v = np.geomspace(v_lo, v_hi, n_speeds) if n_speeds > 1 and v_hi > v_lo else np.array([v_hi])
    speed_list = sorted(set(float(x) for x in grid_v) | {float(rec.binding_velocity_m_s)})
    phase_list = sorted(set(float(x) for x in np.arange(n_phases) / n_phases) | {float(rec.binding_phase)})
    # law options exactly as recommend() resolved them
    cv = characteristic_velocity
    if cv is None and lawobj.speed_dependent_constants(stiffness, stiffness_rule):
        cv = v_hi
    demdt_kw = dict(law_kw, characteristic_velocity=cv)
    k_engine = engine_stiffness(eng, pair, lawname, stiffness, stiffness_rule, no_tension)
    touching = eng.wall_touching(pair, lawname)
    cases = [(v, ph, touching.touch_phase if (touching is not None and ph == 0.0) else ph)
             for v in speed_list for ph in phase_list]
    vs = np.array([c[0] for c in cases])
    run_ph = np.array([c[2] for c in cases])
    t0 = time.perf_counter()
    ours = collide(pair=pair, velocity=vs, dt=dt, phase=run_ph, backend=backend, **demdt_kw)
    t_demdt = time.perf_counter() - t0
    gaps = [ph * v * dt for v, _, ph in cases]          # the same product collide() forms
    setups = [make_setup(pair, lawname, v, dt, stiffness=k_engine, characteristic_velocity=cv,
                         no_tension=no_tension, initial_gap=g) for (v, _, _), g in zip(cases, gaps)]
    t0 = time.perf_counter()
    theirs = eng.run_setups(setups, timeout=timeout)
    t_engine = time.perf_counter() - t0
    e0 = pair.restitution
    e_ours = np.asarray(ours.restitution, dtype=float).reshape(-1)
    st_ours = np.asarray(ours.status).reshape(-1)
    steps_ours = np.asarray(ours.steps).reshape(-1)
    rows = []
    bind_diff = math.nan
    for i, ((v, req, ph), g, res) in enumerate(zip(cases, gaps, theirs)):
        ed, ee = float(e_ours[i]), res.restitution
        status, msg = res.status, res.message
        if status == "ok" and str(st_ours[i]) != "ok":
            status, msg = "demdt_" + str(st_ours[i]), ours.message((i,))
        if ph != req:
            msg = (msg + "; " if msg else "") + f"phase 0 run at {ph:g} ({eng.name} wall touching rule)"
        rel = abs(ee - ed) / abs(ed) if (status == "ok" and ed != 0) else math.nan
        binding = v == rec.binding_velocity_m_s and req == rec.binding_phase
        a_d = _alpha(ed, e0)
        if binding and check_binding and ph == req and math.isfinite(a_d):
            bind_diff = abs(a_d - rec.predicted_error_percent) / 100.0 * e0 / abs(ed)
        rows.append(RecommendedRow(
            velocity=v, phase=ph, requested_phase=req, initial_gap=g, binding=binding, e_engine=ee, e_demdt=ed,
            alpha_engine=_alpha(ee, e0), alpha_demdt=a_d, rel_diff=rel, steps_engine=res.steps,
            steps_demdt=int(steps_ours[i]), wall_time_engine_s=res.wall_time_s, loop_time_engine_s=res.loop_time_s,
            status=status, message=msg))
    case.update(pair=pair.label, is_wall=pair.is_wall, restitution=e0, stiffness=setups[0].stiffness,
                characteristic_velocity=cv if lawobj.takes_stiffness and k_engine is None else None)
    return RecommendedValidationReport(eng.name, eng.version(), lawname, case, summary, target, tol, rows,
                                       binding_prediction_rel_diff=bind_diff, wall_time_recommend_s=t_rec,
                                       wall_time_demdt_s=t_demdt, wall_time_engine_s=t_engine)
