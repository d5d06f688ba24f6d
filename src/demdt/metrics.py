"""Collision metrics: one registry, keyed by documented names, of what a time step is held to.

Each :class:`Metric` says what it measures (its equation), how its value is read from a collision
outcome, what it is compared with, and how the error is defined. An outcome (:class:`Outcome`) is
read once from either source:

* a simulated batch, :func:`demdt.collide`'s ``CollisionResults`` (:func:`outcome_of_results`);
* the dt -> 0 oblique reference, :class:`demdt.oblique_reference.ObliqueCollision`
  (:func:`outcome_of_reference`), or the head-on dt -> 0 collision of a law
  (:meth:`demdt.laws._Law.continuous`, :func:`outcome_of_continuous`).

Frame (docs/oblique.md): normal x, tangent y, spins about +z; sphere a at -x moving +x, body b
(sphere or wall) at +x. V_n > 0 is the normal approach speed, u = v_a,y - v_b,y the relative
tangential velocity of the centres, w = u + omega_a L_a + omega_b L_b the slip velocity of a's
contact point relative to b's (L = R at separation, when the overlap is 0); primes mark values
after separation.

Metrics (errors in percent; ``ref`` is the reference value of the same case):

    restitution             e = -v_n'/V_n. The paper's alpha (eq 20): 100 |e - e_pair| / e_pair,
                            against the pair's input e (not the law's dt -> 0 e), as always.
    spin                    omega_a', omega_b' (rad/s). 100 max_i |omega_i' - omega_i,ref'| / |omega_i,ref'|
                            over the spheres that rotate (a, and b of a sphere pair), each against
                            its own reference; a sphere whose reference spin is 0 does not count.
    tangential-restitution  e_t = w'/w (contact point; negative: the point reversed, Maw et al. 1976).
                            100 |e_t - e_t,ref|: an absolute error in percentage points of w,
                            because e_t,ref passes through 0 (micro-slip, and Psi1 = 7 in gross
                            sliding) where a relative error has no meaning.
    rebound-angle           theta' = atan2(u', -v_n') in degrees (direction of the relative
                            rebound velocity of the centres from the normal).
                            100 |theta' - theta'_ref| / |theta'_ref|.
    peak-force, max-overlap, contact-duration
                            F_max, delta_max, t_c of the normal motion. 100 |x / x_ref - 1| against
                            the dt -> 0 collision of the same law at V_n.

A metric is *not applicable* to a case whose reference makes its error undefined: spin,
tangential restitution and rebound angle at a head-on impact without spin (omega'_ref = 0, w = 0,
theta'_ref = 0). Its error there is NaN **and**
``applicable`` is False (:class:`MetricError`); reports print "n/a" and the JSON ``null`` with the
reason, and a worst case over cases skips them (:func:`worst`). Nothing is NaN without that flag.

References: the normal metrics compare with the law's exact dt -> 0 collision at V_n; the
tangential ones with the kernel's own dt -> 0 limit, extrapolated (:func:`kernel_reference`), which
the independent ODE solution (:func:`ode_reference`) checks in the tests; docs/physics.md
('Metrics') gives the choice, the agreement and the cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import DemdtInputError

__all__ = ["Metric", "MetricError", "Outcome", "METRICS", "get_metric", "outcome_of_results", "outcome_of_reference",
           "outcome_of_continuous", "error", "worst", "signed_restitution_error", "tangential_restitution",
           "rebound_angle_deg", "kernel_reference", "ode_reference", "stack", "take_cases", "TANGENTIAL_KIND", "NORMAL_KIND", "SPIN_NEGLIGIBLE"]

NORMAL_KIND, TANGENTIAL_KIND = "normal", "tangential"
SPIN_NEGLIGIBLE = 1e-9
"""A reference |omega'| R (spin), |w| (slip before) or |u'| (rebound angle) below this fraction of
the impact speed counts as zero, and the metric is not applicable there: the round-off of a case
without tangential motion."""


# ------------------------------------------------------------------------------- definitions
def tangential_restitution(slip_before, slip_after):
    """Contact-point tangential restitution e_t = w'/w (dimensionless).

    Scalars: a float, or None when w = 0 (not applicable). Arrays: NaN where w = 0 (the
    applicability mask is ``slip_before != 0``)."""
    if np.ndim(slip_before) == 0 and np.ndim(slip_after) == 0:
        return float(slip_after) / float(slip_before) if slip_before != 0.0 else None
    w0 = np.asarray(slip_before, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w0 != 0.0, np.asarray(slip_after, dtype=float) / np.where(w0 != 0.0, w0, 1.0), np.nan)


def rebound_angle_deg(normal_velocity_after, tangential_velocity_after):
    """Rebound angle theta' = atan2(u', -v_n') in degrees: the direction of the relative velocity of
    the centres after separation, measured from the normal (v_n' = v_a,x - v_b,x after, < 0 when
    separating; u' = v_a,y - v_b,y after). A float for scalars."""
    out = np.degrees(np.arctan2(np.asarray(tangential_velocity_after, dtype=float),
                                -np.asarray(normal_velocity_after, dtype=float)))
    return float(out) if np.ndim(out) == 0 else out


@dataclass(frozen=True)
class Outcome:
    """What a collision ends with (SI; arrays of one shape, or floats). ``impact_speed``: |V|
    before (m/s), the scale of "negligible"; radius_b 0 for a wall."""

    restitution: np.ndarray
    target_restitution: np.ndarray
    normal_velocity_after: np.ndarray
    tangential_velocity_after: np.ndarray
    spin_a_after: np.ndarray
    spin_b_after: np.ndarray
    slip_velocity_before: np.ndarray
    slip_velocity_after: np.ndarray
    peak_force: np.ndarray
    max_overlap: np.ndarray
    contact_duration: np.ndarray
    impact_speed: np.ndarray
    radius_a: float
    radius_b: float  # 0 for a wall (it does not rotate)
    ok: np.ndarray


def outcome_of_results(res, radius_a: float | None = None, radius_b: float | None = None) -> Outcome:
    """The outcome of a :func:`demdt.collide` batch (``CollisionResults``: its oblique fields
    normal_velocity_after, tangential_velocity_after, spin_a_after, spin_b_after,
    slip_velocity_before/after; a head-on batch has them at 0). radius_a/radius_b (m; radius_b 0 for
    a wall) are used only for the negligible-spin scale (default 1 m, 0)."""

    def get(name):
        return np.asarray(getattr(res, name), dtype=float)

    vn = get("velocity")
    return Outcome(get("restitution"), get("target_restitution"), get("normal_velocity_after"),
                   get("tangential_velocity_after"), get("spin_a_after"), get("spin_b_after"),
                   get("slip_velocity_before"), get("slip_velocity_after"), get("peak_force"), get("max_overlap"),
                   get("contact_duration"), np.hypot(vn, get("tangential_velocity")),
                   1.0 if radius_a is None else radius_a, 0.0 if radius_b is None else radius_b, np.asarray(res.ok))


def outcome_of_reference(ref, pair, normal_velocity: float, tangential_velocity: float = 0.0,
                         continuous=None) -> Outcome:
    """The outcome of the dt -> 0 oblique reference ``ref`` (:class:`~demdt.oblique_reference.ObliqueCollision`)
    of ``pair`` at normal approach speed ``normal_velocity`` and tangential ``tangential_velocity``
    (m/s, u before). Peak force (which the reference does not track) comes from ``continuous`` (the
    law's head-on dt -> 0 collision at that V_n: with a fixed normal the normal motion does not
    feel the tangential one), NaN without it."""
    peak = continuous.peak_force if continuous is not None else math.nan
    return Outcome(ref.normal_restitution, pair.restitution, ref.normal_velocity_m_s, ref.tangential_velocity_m_s,
                   ref.spin_a_rad_s, ref.spin_b_rad_s, ref.slip_velocity_before_m_s, ref.slip_velocity_after_m_s,
                   peak, ref.max_overlap_m, ref.contact_duration_s, math.hypot(normal_velocity, tangential_velocity),
                   pair.radius_a, 0.0 if pair.is_wall else pair.radius_b, ref.status == "ok")


def outcome_of_continuous(cont, pair, normal_velocity: float) -> Outcome:
    """The outcome of a head-on dt -> 0 collision (:class:`demdt.laws.ContinuousCollision`): no
    tangential motion (spins and slip exactly 0)."""
    return Outcome(cont.restitution, pair.restitution, -cont.restitution * normal_velocity, 0.0, 0.0, 0.0, 0.0, 0.0,
                   cont.peak_force, cont.max_overlap, cont.contact_duration, normal_velocity, pair.radius_a,
                   0.0 if pair.is_wall else pair.radius_b, True)


@dataclass(frozen=True)
class MetricError:
    """The error (%) of one metric per case, NaN exactly where ``applicable`` is False (with
    ``reason`` saying why) or where the simulated case did not end cleanly (``ok`` False)."""

    metric: str
    error_percent: np.ndarray
    applicable: np.ndarray
    reason: str = ""


@dataclass(frozen=True)
class Metric:
    """One metric: ``name`` (the documented key), ``meaning`` (one line with the error's equation),
    ``kind`` (``normal``: a function of the normal motion only, so of V_n only with a fixed
    normal; ``tangential``: needs the tangential motion), ``error_of(sim, ref)`` -> (error %,
    applicable) arrays, and ``not_applicable`` (why a case may have no value)."""

    name: str
    meaning: str
    kind: str
    error_of: Callable
    not_applicable: str = ""


def _relative(sim, ref):
    ref = np.asarray(ref, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 100.0 * np.abs(np.asarray(sim, dtype=float) / ref - 1.0)


def signed_restitution_error(restitution, target_restitution):
    """100 (e_sim - e) / e (%): the signed restitution error, whose magnitude is the paper's alpha
    (eq 20) and the ``restitution`` metric (:func:`demdt.collide`'s ``signed_error_percent``)."""
    e0 = np.asarray(target_restitution, dtype=float)
    return 100.0 * (np.asarray(restitution, dtype=float) - e0) / e0


def _restitution(sim: Outcome, ref: Outcome):
    e0 = np.asarray(sim.target_restitution, dtype=float)
    return np.abs(signed_restitution_error(sim.restitution, e0)), np.ones(np.shape(e0), bool)


def _normal(attr):
    def f(sim: Outcome, ref: Outcome):
        err = _relative(getattr(sim, attr), getattr(ref, attr))
        return err, np.ones(np.shape(err), bool)
    return f


def _spin(sim: Outcome, ref: Outcome):
    scale = SPIN_NEGLIGIBLE * np.asarray(ref.impact_speed, dtype=float)
    worst, any_ok = None, None
    for name, radius in (("spin_a_after", ref.radius_a), ("spin_b_after", ref.radius_b)):
        if radius == 0.0:
            continue  # a wall does not rotate
        r = np.asarray(getattr(ref, name), dtype=float)
        ok = np.abs(r) * radius > scale
        with np.errstate(divide="ignore", invalid="ignore"):
            e = np.where(ok, 100.0 * np.abs(np.asarray(getattr(sim, name)) - r) / np.where(ok, np.abs(r), 1.0), -np.inf)
        worst = e if worst is None else np.maximum(worst, e)
        any_ok = ok if any_ok is None else any_ok | ok
    return np.where(any_ok, worst, np.nan), any_ok


def _tangential_restitution(sim: Outcome, ref: Outcome):
    w0 = np.asarray(ref.slip_velocity_before, dtype=float)
    ok = np.abs(w0) > SPIN_NEGLIGIBLE * np.asarray(ref.impact_speed, dtype=float)
    e_sim = tangential_restitution(np.where(ok, sim.slip_velocity_before, 1.0), sim.slip_velocity_after)
    e_ref = tangential_restitution(np.where(ok, w0, 1.0), ref.slip_velocity_after)
    return np.where(ok, 100.0 * np.abs(np.asarray(e_sim) - np.asarray(e_ref)), np.nan), ok


def _rebound_angle(sim: Outcome, ref: Outcome):
    th_ref = np.asarray(rebound_angle_deg(ref.normal_velocity_after, ref.tangential_velocity_after))
    u_ref = np.asarray(ref.tangential_velocity_after, dtype=float)
    ok = np.abs(u_ref) > SPIN_NEGLIGIBLE * np.asarray(ref.impact_speed, dtype=float)
    th = np.asarray(rebound_angle_deg(sim.normal_velocity_after, sim.tangential_velocity_after))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, 100.0 * np.abs(th - th_ref) / np.where(ok, np.abs(th_ref), 1.0), np.nan), ok


_HEAD_ON = "head-on without spin: the reference value is 0"
METRICS: dict[str, Metric] = {m.name: m for m in (
    Metric("restitution", "the paper's alpha (eq 20): 100 |e_sim - e| / e (normal restitution)", NORMAL_KIND,
           _restitution),
    Metric("spin", "rebound spin: 100 |omega'_sim - omega'_ref| / |omega'_ref|, worst of the spheres that rotate",
           TANGENTIAL_KIND, _spin, _HEAD_ON),
    Metric("tangential-restitution", "contact point e_t = w'/w: 100 |e_t,sim - e_t,ref| (percentage points)",
           TANGENTIAL_KIND, _tangential_restitution, _HEAD_ON + " (no slip velocity)"),
    Metric("rebound-angle", "atan2(u', e V_n): 100 |theta'_sim - theta'_ref| / |theta'_ref|", TANGENTIAL_KIND,
           _rebound_angle, _HEAD_ON),
    Metric("peak-force", "100 |F_max,sim / F_max,0 - 1| against the dt -> 0 collision of the same law", NORMAL_KIND,
           _normal("peak_force")),
    Metric("max-overlap", "100 |delta_max,sim / delta_max,0 - 1| against the dt -> 0 collision", NORMAL_KIND,
           _normal("max_overlap")),
    Metric("contact-duration", "100 |t_c,sim / t_c,0 - 1| against the dt -> 0 collision", NORMAL_KIND,
           _normal("contact_duration")),
)}
"""The metrics by name, in the documented order (docs/physics.md, 'Metrics')."""


def get_metric(name: str) -> Metric:
    """The metric called ``name`` (canonical spelling; :data:`demdt.model.vocab.METRICS` resolves a
    user's word first)."""
    try:
        return METRICS[name]
    except (KeyError, TypeError):
        raise DemdtInputError("metric", name, "valid names are " + ", ".join(METRICS)) from None


def error(name: str, sim: Outcome, ref: Outcome) -> MetricError:
    """The error of metric ``name`` of the simulated outcome ``sim`` against ``ref`` (same shape, or
    ``ref`` broadcasting)."""
    m = get_metric(name)
    shape = np.broadcast_shapes(np.shape(sim.restitution), np.shape(ref.restitution))
    err, ok = m.error_of(sim, ref)
    err = np.broadcast_to(np.where(np.asarray(sim.ok), err, np.nan), shape)
    return MetricError(name, np.array(err), np.array(np.broadcast_to(ok, shape)),
                       m.not_applicable if not np.all(ok) else "")


def worst(err: MetricError, failed_is_infinite: bool = True) -> np.ndarray:
    """The error with not-applicable cases at -inf (they never bind a worst case) and cases that did
    not end cleanly at +inf (``failed_is_infinite``: an unstable step is never safe)."""
    e = np.where(err.applicable, err.error_percent, -np.inf)
    if failed_is_infinite:
        e = np.where(err.applicable & ~np.isfinite(err.error_percent), np.inf, e)
    return e


# ------------------------------------------------------------------------------- references
EXTRAPOLATION_STEPS = 2000
"""The kernel reference runs each case at dt = t_c/2000 and t_c/4000 (t_c of the law at V_n)."""
EXTRAPOLATION_PHASES = 4
"""Contact phases (k/4) the kernel reference averages over at each step, so that the phase
saw-tooth of a single run does not enter the extrapolation."""
OUTCOME_FIELDS = ("restitution", "target_restitution", "normal_velocity_after", "tangential_velocity_after",
                  "spin_a_after", "spin_b_after", "slip_velocity_before", "slip_velocity_after", "peak_force",
                  "max_overlap", "contact_duration", "impact_speed", "ok")
_TANGENTIAL_FIELDS = ("tangential_velocity_after", "spin_a_after", "spin_b_after", "slip_velocity_after")


def kernel_reference(pair, collide_kwargs: dict, normal_velocity, tangential_velocity, spin_a: float = 0.0,
                     spin_b: float = 0.0, normal_reference: Outcome | None = None) -> Outcome:
    """The dt -> 0 outcome of the cases (V_n, u) of ``pair`` (arrays of one shape), extrapolated
    from the kernel itself: every case at dt_1 = t_c/EXTRAPOLATION_STEPS and dt_2 = dt_1/2, averaged
    over EXTRAPOLATION_PHASES contact phases, then Richardson for a first-order error,

        x_0 = 2 x(dt_2) - x(dt_1),

    for the tangential fields (u', omega_a', omega_b', w'); the normal fields are
    ``normal_reference``'s (the law's exact dt -> 0 collision at V_n, :func:`outcome_of_continuous`)
    when given, else extrapolated the same way. ``collide_kwargs``: the law, integrator and
    tangential-variant keywords of the batch whose error is measured (the reference is the limit of
    the same model). The choice of this reference over the ODE of
    :mod:`demdt.oblique_reference`, its accuracy against the ODE and the cost of both: docs/physics.md
    ('Metrics').
    """
    from .batch import collide
    from .laws import get_law

    vn = np.asarray(normal_velocity, dtype=float)
    u = np.broadcast_to(np.asarray(tangential_velocity, dtype=float), vn.shape)
    lawobj = get_law(collide_kwargs.get("law", "hertz-mindlin"))
    constants = lawobj.constants(pair, no_tension=collide_kwargs.get("no_tension", False),
                                 damping=collide_kwargs.get("damping", "formula"),
                                 stiffness=collide_kwargs.get("stiffness"),
                                 stiffness_rule=collide_kwargs.get("stiffness_rule", "liggghts"),
                                 characteristic_velocity=collide_kwargs.get("characteristic_velocity"))
    t_c = np.array([lawobj.contact_time(pair, constants, v) for v in vn.ravel()]).reshape(vn.shape)
    dt1 = t_c / EXTRAPOLATION_STEPS
    phases = np.arange(EXTRAPOLATION_PHASES) / EXTRAPOLATION_PHASES
    dts = np.stack([dt1, 0.5 * dt1], axis=-1)[..., None]  # (..., 2, phases)
    res = collide(pair=pair, velocity=vn[..., None, None], tangential_velocity=u[..., None, None], spin_a=spin_a,
                  spin_b=spin_b, dt=dts, phase=phases, **collide_kwargs)
    sim = outcome_of_results(res, pair.radius_a, 0.0 if pair.is_wall else pair.radius_b)
    ok = np.all(np.asarray(sim.ok), axis=(-2, -1))

    def limit(name):
        x = np.asarray(getattr(sim, name), dtype=float).mean(axis=-1)
        return 2.0 * x[..., 1] - x[..., 0]

    base = normal_reference
    fields = {f: limit(f) for f in OUTCOME_FIELDS if f != "ok"}
    fields["slip_velocity_before"] = np.asarray(sim.slip_velocity_before)[..., 0, 0]
    fields["impact_speed"] = np.hypot(vn, u)
    if base is not None:
        for f in OUTCOME_FIELDS:
            if f not in _TANGENTIAL_FIELDS and f not in ("slip_velocity_before", "impact_speed", "ok"):
                fields[f] = np.broadcast_to(np.asarray(getattr(base, f), dtype=float), vn.shape)
    return Outcome(**fields, ok=ok, radius_a=pair.radius_a, radius_b=0.0 if pair.is_wall else pair.radius_b)


def ode_reference(pair, constants, normal_velocity: float, tangential_velocity: float = 0.0,
                  spin_a: float = 0.0, spin_b: float = 0.0, *, friction: float | None = None,
                  tangential_engine: str = "liggghts", tangential_damping: bool = True,
                  tangential_stiffness_ratio: float | None = None, geometry: str = "fixed-normal",
                  rtol: float = 1e-9) -> Outcome:
    """The dt -> 0 outcome of one case from the independent ODE solution
    (:func:`demdt.oblique_reference.oblique_collision`, at ``rtol``) in the tangential variant of
    :func:`demdt.collide`'s keywords of the same names; the law's head-on solution when u = omega_a =
    omega_b = 0. The check of :func:`kernel_reference` (tests) and of the metric definitions against
    closed forms; too slow for a search (docs/physics.md, 'Metrics')."""
    from .laws import get_law
    from .laws.tangential import tangential_constants
    from .oblique_reference import oblique_collision

    cont = get_law(constants.law).continuous(pair, constants, normal_velocity)
    if tangential_velocity == 0.0 and spin_a == 0.0 and spin_b == 0.0:
        return outcome_of_continuous(cont, pair, normal_velocity)
    tc = tangential_constants(pair, constants, pair.friction if friction is None else friction,
                              engine=tangential_engine, tangential_damping_on=tangential_damping,
                              stiffness_ratio=tangential_stiffness_ratio)
    ref = oblique_collision(pair, constants, tc, normal_velocity, tangential_velocity, spin_a, spin_b, rtol=rtol,
                            geometry=geometry)
    return outcome_of_reference(ref, pair, normal_velocity, tangential_velocity, cont)


def take_cases(outcome: Outcome, cases) -> Outcome:
    """``outcome`` (arrays of shape (1, cases, 1)) restricted to the case indices ``cases``."""
    arrays = {f: np.asarray(getattr(outcome, f))[:, cases] for f in OUTCOME_FIELDS}
    return Outcome(**arrays, radius_a=outcome.radius_a, radius_b=outcome.radius_b)


def stack(outcomes: list[Outcome], shape: tuple = None) -> Outcome:
    """One :class:`Outcome` of arrays from outcomes of single cases (of one pair), reshaped to ``shape``."""
    first = outcomes[0]
    shape = (len(outcomes),) if shape is None else shape
    arrays = {f: np.array([getattr(o, f) for o in outcomes]).reshape(shape) for f in OUTCOME_FIELDS}
    return Outcome(**arrays, radius_a=first.radius_a, radius_b=first.radius_b)
