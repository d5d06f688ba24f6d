"""Oblique impacts in a real engine against demdt's engine-exact kernel and the dt -> 0 reference.

:func:`validate_oblique` runs a matrix of planar oblique collisions (issue 9 frame, docs/oblique.md:
sphere a at -x moving +x with +u/2 along y for equal masses, body b mirrored or a wall at +x, spins
about +z) in the engine and in :func:`demdt.collide` with the engine's tangential variant
(``tangential_engine`` = the engine's :attr:`~demdt.engines.base.EngineTraits.tangential_engine`,
``geometry`` = its ``pair_geometry`` for sphere pairs, its k_t/K and ``tangential_damping``), for
each case x dt/t_c x contact phase, and compares the rebound velocities and spins (tolerance 1e-9
relative, :func:`relative_difference`) and the number of steps that ended in contact (equal). Every row also carries the continuous (dt -> 0) solution
:func:`demdt.oblique_reference.oblique_collision` with the engine's rules, and the engine's
deviation from it (what the step costs), normalised by the impact speed |V| (velocities) and
|V|/R_a (spins).

The cases (:func:`standard_cases`): two equal paper-steel spheres (R = 3 cm), steel R = 3 cm on glass
R = 2 cm, steel R = 3 cm on a glass wall; each in the sticking (Psi1 = 0.1), micro-slip (Psi1 = 3)
and gross-sliding (Psi1 = 10) regimes and with initial spins, at V_n = 5 m/s and mu = 0.3, where
Psi1 = 2 u/(mu (1 + e) V_n) is Chung & Ooi's normalised incidence (docs/oblique.md).
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import DemdtInputError, check_real
from ..laws import get_law
from ..laws.tangential import tangential_constants
from ..model.materials import PAPER_STEEL, Material
from ..model.pair import Pair
from . import get_engine
from .base import Engine, make_setup
from .reports import ObliqueRow, ObliqueValidationReport

DEFAULT_FRACTIONS = (0.2, 0.02, 0.002)     # dt = t_c/5 ... t_c/500
DEFAULT_PHASES = (0.0, 0.5)
DEFAULT_PHASE_COUNT = 2
OBLIQUE_TOLERANCE = 1e-9
DEFAULT_TIMEOUT_S = 300.0
NORMAL_VELOCITY = 5.0
FRICTION = 0.3
REGIMES = ("sticking", "micro-slip", "gross-sliding", "spin")
_PSI1 = {"sticking": 0.1, "micro-slip": 3.0, "gross-sliding": 10.0, "spin": 1.0}
RELATIVE_FLOOR = 1e-3
"""Values below this fraction of their scale (|V| for velocities, |V|/R_a for spins) are compared
absolutely against that floor (:func:`relative_difference`)."""
GLASS = Material(density=2500.0, youngs_modulus=63e9, poisson_ratio=0.22, restitution=0.9, name="glass",
                 friction=FRICTION)
"""Soda-lime glass as in tests/test_engines.py (E = 63 GPa, nu = 0.22, rho = 2500 kg/m^3)."""


@dataclass(frozen=True)
class ObliqueCase:
    """One oblique collision (SI): pair, approach speed V_n, relative tangential velocity u =
    v_a,y - v_b,y of the centres, spins about +z, Coulomb mu; ``name`` and ``regime`` label the row."""

    name: str
    regime: str
    pair: Pair
    normal_velocity: float
    tangential_velocity: float
    spin_a: float = 0.0
    spin_b: float = 0.0
    friction: float = FRICTION
    no_tension: bool = False


def standard_cases(regimes=REGIMES) -> list[ObliqueCase]:
    """The case matrix of the module docstring (3 geometries x ``regimes``)."""
    pairs = {
        "spheres equal": Pair.spheres(PAPER_STEEL, 0.03, friction=FRICTION),
        "spheres unequal": Pair.spheres(PAPER_STEEL, 0.03, GLASS, 0.02, restitution=0.8, friction=FRICTION),
        "wall": Pair.sphere_wall(PAPER_STEEL, 0.03, GLASS, restitution=0.7, friction=FRICTION),
    }
    out = []
    for name, pair in pairs.items():
        for regime in regimes:
            if regime not in _PSI1:
                raise DemdtInputError("regime", regime, "valid regimes are " + ", ".join(REGIMES))
            v = NORMAL_VELOCITY
            u = _PSI1[regime] * FRICTION * (1.0 + pair.restitution) * v / 2.0
            spin_a, spin_b = (100.0, 0.0 if pair.is_wall else -60.0) if regime == "spin" else (0.0, 0.0)
            out.append(ObliqueCase(name, regime, pair, v, u, spin_a, spin_b))
    return out


def relative_difference(x: float, ref: float, scale: float) -> float:
    """|x - ref| / max(|ref|, RELATIVE_FLOOR * scale): relative, except for values that are tiny
    against their ``scale`` (a spin that stays ~0, a tangential velocity that crosses 0)."""
    if not (math.isfinite(x) and math.isfinite(ref)):
        return math.nan
    return abs(x - ref) / max(abs(ref), RELATIVE_FLOOR * scale)


def demdt_oblique_available() -> str:
    """'' when :func:`demdt.collide` has the engine-exact oblique mode, else what is missing."""
    from ..batch import collide  # noqa: PLC0415
    params = inspect.signature(collide).parameters
    missing = [p for p in ("tangential_velocity", "friction", "spin_a", "spin_b", "tangential_engine",
                           "tangential_damping", "tangential_stiffness_ratio", "geometry") if p not in params]
    if missing:
        return "demdt.collide has no oblique mode yet (missing: " + ", ".join(missing) + ")"
    return ""


def _quantities(normal, tangential, spin_a, spin_b) -> tuple[float, float, float, float]:
    return float(normal), float(tangential), float(spin_a), float(spin_b)


def _reference(case: ObliqueCase, eng: Engine, law: str, normal, ratio):
    from ..oblique_reference import oblique_collision  # noqa: PLC0415
    pair = case.pair
    tc = tangential_constants(pair, normal, case.friction, engine=eng.traits.tangential_engine,
                              stiffness_ratio=ratio)
    geometry = "fixed-normal" if pair.is_wall else eng.traits.pair_geometry
    return oblique_collision(pair, normal, tc, case.normal_velocity, case.tangential_velocity, case.spin_a,
                             case.spin_b, geometry=geometry)


def validate_oblique(engine: Engine | str, law: str = "hertz-mindlin", cases=None, fractions=DEFAULT_FRACTIONS,
                     phases=DEFAULT_PHASES, *, tolerance: float = OBLIQUE_TOLERANCE,
                     timeout: float = DEFAULT_TIMEOUT_S, backend: str = "numba") -> ObliqueValidationReport:
    """Run every case x fraction (dt = fraction x t_c at V_n) x phase (gap = phase V_n dt) in the
    engine (one batch) and in demdt's engine-exact mode, plus the dt -> 0 reference per case.

    The linear law takes LIGGGHTS' stiffness rule at V_n (both engines, as in plain validation) and
    the engine's own k_t/K (:meth:`Engine.tangential_stiffness_ratio`). Where the engine's wall counts
    exact touching as contact, phase 0 runs at the quirk's ``touch_phase`` on both sides. Returns an
    :class:`ObliqueValidationReport`; when demdt has no oblique mode yet its columns are nan and the
    report says what is missing. Raises DemdtInputError for bad input or a missing engine.
    """
    from .validation import _installed  # noqa: PLC0415

    eng = _installed(engine)
    lawobj = get_law(law)
    lawname = lawobj.name
    tol = check_real("tolerance", tolerance, low=0.0)
    case_list = standard_cases() if cases is None else list(cases)
    fr = [check_real("fractions", f, low=0.0) for f in np.atleast_1d(np.asarray(fractions, dtype=float))]
    ph = [check_real("phases", p, low=0.0, high=1.0, low_open=False, high_open=True)
          for p in np.atleast_1d(np.asarray(phases, dtype=float))]
    if not case_list or not fr or not ph:
        raise DemdtInputError("cases", len(case_list), "expected at least one case, fraction and phase")
    runs, setups = [], []
    for ci, case in enumerate(case_list):
        pair = case.pair
        normal = _normal(lawobj, case)
        t_c = lawobj.contact_time(pair, normal, case.normal_velocity)
        touching = eng.wall_touching(pair, lawname)
        for f in fr:
            dt = f * t_c
            for p in ph:
                run_p = touching.touch_phase if (touching is not None and p == 0.0) else p
                gap = run_p * case.normal_velocity * dt
                s = make_setup(pair, lawname, case.normal_velocity, dt, no_tension=case.no_tension,
                               initial_gap=gap, friction=case.friction,
                               tangential_velocity=case.tangential_velocity, spin_a=case.spin_a,
                               spin_b=case.spin_b)
                runs.append((ci, f, p, run_p, dt, gap))
                setups.append(s)
    t0 = time.perf_counter()
    theirs = eng.run_setups(setups, timeout=timeout)
    t_engine = time.perf_counter() - t0
    missing = demdt_oblique_available()
    t0 = time.perf_counter()
    ours = None if missing else _run_demdt(eng, lawname, case_list, runs, setups, backend)
    t_demdt = time.perf_counter() - t0
    refs = {}
    rows = []
    for i, ((ci, f, p, run_p, dt, gap), s, res) in enumerate(zip(runs, setups, theirs)):
        case = case_list[ci]
        if ci not in refs:
            refs[ci] = _reference(case, eng, lawname, _normal(lawobj, case), eng.tangential_stiffness_ratio(s))
        ref = refs[ci]
        v_scale = math.hypot(case.normal_velocity, case.tangential_velocity)
        scales = (v_scale, v_scale, v_scale / case.pair.radius_a, v_scale / case.pair.radius_a)
        q_eng = _quantities(res.normal_velocity_after, res.tangential_velocity_after, res.spin_a, res.spin_b) \
            if res.ok else (math.nan,) * 4
        q_ref = _quantities(ref.normal_velocity_m_s, ref.tangential_velocity_m_s, ref.spin_a_rad_s,
                            ref.spin_b_rad_s) if ref.status == "ok" else (math.nan,) * 4
        status, msg = res.status, res.message
        n_dem = -1
        if ours is not None:
            q_dem, n_dem, st_dem, msg_dem = ours[i]
            if status == "ok" and st_dem != "ok":
                status, msg = "demdt_" + st_dem, msg_dem
        else:
            q_dem = (math.nan,) * 4
            if status == "ok":
                status, msg = "demdt_unavailable", missing
        diffs = tuple(relative_difference(a, b, sc) for a, b, sc in zip(q_eng, q_dem, scales))
        devs = tuple(abs(a - b) / sc for a, b, sc in zip(q_eng, q_ref, scales))
        if p != run_p:
            msg = (msg + "; " if msg else "") + f"phase 0 run at {run_p:g} ({eng.name} wall touching rule)"
        rows.append(ObliqueRow(
            case=case.name, regime=case.regime, is_wall=case.pair.is_wall, fraction=f, dt=dt, phase=run_p,
            requested_phase=p, initial_gap=gap, normal_velocity=case.normal_velocity,
            tangential_velocity=case.tangential_velocity, spin_a=case.spin_a, spin_b=case.spin_b,
            friction=case.friction, engine_after=q_eng, demdt_after=q_dem, reference_after=q_ref,
            rel_diff=tuple(diffs), max_rel_diff=_max(diffs), deviation_from_reference=_max(devs),
            contact_steps_engine=res.contact_steps, contact_steps_demdt=n_dem,
            contact_duration_reference=ref.contact_duration_s,
            steps_engine=res.steps, wall_time_engine_s=res.wall_time_s, status=status, message=msg))
    case_info = dict(law=lawname, integrator=eng.traits.integrator, tangential_engine=eng.traits.tangential_engine,
                     pair_geometry=eng.traits.pair_geometry, fractions=fr, phases=ph,
                     demdt_oblique=missing or "available")
    return ObliqueValidationReport(engine=eng.name, engine_version=eng.version(), law=lawname, case=case_info,
                                   tolerance=tol, rows=rows, wall_time_engine_s=t_engine, wall_time_demdt_s=t_demdt)


def _normal(lawobj, case: ObliqueCase):
    """The normal constants of ``case``: a law that takes a stiffness takes LIGGGHTS' rule at V_n."""
    return lawobj.constants(case.pair, no_tension=case.no_tension,
                            characteristic_velocity=case.normal_velocity if lawobj.takes_stiffness else None)


def _max(values) -> float:
    vals = [v for v in values if math.isfinite(v)]
    return max(vals) if len(vals) == len(values) else math.nan


def _run_demdt(eng: Engine, law: str, cases, runs, setups, backend):
    """demdt's engine-exact results per run: ((normal, tangential, spin_a, spin_b) after, contact steps,
    status, message)."""
    from ..batch import collide  # noqa: PLC0415
    out = []
    for (ci, _f, _p, _rp, dt, gap), s in zip(runs, setups):
        case = cases[ci]
        kw = dict(pair=case.pair, velocity=case.normal_velocity, dt=dt, initial_gap=gap, law=law,
                  no_tension=case.no_tension, integrator=eng.traits.integrator, damping=eng.traits.damping,
                  backend=backend, tangential_velocity=case.tangential_velocity, friction=case.friction,
                  spin_a=case.spin_a, spin_b=case.spin_b, tangential_engine=eng.traits.tangential_engine,
                  tangential_damping=s.tangential_damping,
                  geometry="fixed-normal" if case.pair.is_wall else eng.traits.pair_geometry)
        ratio = eng.tangential_stiffness_ratio(s)
        if ratio is not None:
            kw["tangential_stiffness_ratio"] = ratio
        if s.stiffness is not None:  # a law that takes a stiffness: the engine's K
            kw["stiffness"] = s.stiffness
        r = collide(**kw)
        q = _quantities(np.asarray(r.normal_velocity_after), np.asarray(r.tangential_velocity_after),
                        np.asarray(r.spin_a_after), np.asarray(r.spin_b_after))
        st = str(np.asarray(r.status))
        out.append((q, int(np.asarray(r.contact_steps)), st, "" if st == "ok" else r.message(())))
    return out


__all__ = ["GLASS", "ObliqueCase", "REGIMES", "demdt_oblique_available", "relative_difference", "standard_cases",
           "validate_oblique"]
