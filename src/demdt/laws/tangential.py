"""Tangential contact law: Mindlin (or linear) spring with history, Coulomb cap, damping, torques.

Planar oblique impact in demdt's frame: the normal is x (sphere a at -x moving +x, body b at +x),
the tangent is y, spins are about +z. A wall is body b with 1/m_b = 0 that does not rotate.

Kinematics (LIGGGHTS ``surface_model_default.h``; LAMMPS ``granular_model.cpp``):

    w = u + omega_a L_a + omega_b L_b                      slip velocity of a's contact point
                                                           relative to b's, along +y
    u = v_a,y - v_b,y                                      relative tangential velocity of the centres
    L = R - delta/2 in w and the torques    (``lever_arm_rule`` CONTACT: LIGGGHTS)
    L = R in both                           (RIGID: rigid-body theory; LAMMPS walls)
    L = R in w, R - delta/2 in the torques  (SLIP_RIGID: LAMMPS sphere pairs, granular_model.cpp)

The tangential force F_t acts on a along +y (on b: -F_t). The torques about +z are

    tau_a = L_a F_t,        tau_b = L_b F_t                (walls: no torque, no rotation)

and a solid sphere's inertia is I = 2/5 m R^2.

Force law. xi is the tangential history ("shear" in LIGGGHTS), the time integral of w while in
contact, reset to 0 when the contact ends:

    k_t = k_t0 delta^a       (Mindlin, a = 1/2: k_t = 8 G* sqrt(R* delta); linear, a = 0: k_t = ratio K)
    gamma_t = g_t0 delta^b   (tangential dashpot)
    T = -k_t xi - gamma_t w                                 the sticking ("trial") force
    Coulomb limit  F_c = mu |F_n|    (F_n the total normal force, elastic + damping)

Two cap rules, both found in the engines' sources (facts cited in docs/oblique.md):

* ``CAP_ELASTIC`` (LIGGGHTS ``tangential history``, ``tangential_model_history.h``): after
  xi += w dt, the *elastic* part k_t |xi| is compared with mu |F_n|. Below: F_t = -k_t xi -
  gamma_t w (the damping is added on top and is not capped, so |F_t| may exceed mu |F_n| while
  sticking). Above: F_t = -mu |F_n| xi/|xi| with no damping, and the history is rescaled to the
  cap, xi = -F_t/k_t.
* ``CAP_TOTAL`` (LAMMPS ``pair granular`` ``tangential linear_history`` and ``mindlin``,
  ``gran_sub_mod_tangential.cpp``): after xi += w dt the *total* T is compared with mu |F_n|.
  Above: F_t = mu |F_n| T/|T| and the history is set to the elastic part of the capped force,
  xi = -(F_t + gamma_t w)/k_t.

Every function above :class:`TangentialConstants` takes and returns plain floats (or tuples of
floats), holds no Python objects and calls no other function, so that each can be numba-jitted
unchanged (tested); :func:`tangential_constants` is the one builder that turns a
:class:`demdt.Pair` and the normal law's constants into the numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DemdtInputError, check_choice, check_real

CAP_ELASTIC, CAP_TOTAL = 0, 1
LEVER_CONTACT, LEVER_RIGID, LEVER_SLIP_RIGID = 0, 1, 2
HISTORY_PROJECT, HISTORY_RESCALE = 0, 1
"""How the history follows a turning normal between two steps (planar: a scalar s along the tangent):
PROJECT, LIGGGHTS ``tangential_model_history.h``: xi += w dt, then the component along the new normal
is removed, s' = s (n_old . n_new) + w dt; RESCALE, LAMMPS ``gran_sub_mod_tangential.cpp``
(``rotate_rescale_vec``, then += vtr dt): rotated keeping its magnitude, s' = s + w dt."""
LINEAR_STIFFNESS_RATIO = 2.0 / 7.0
"""Default k_t/k_n of the linear law (demdt's choice; LIGGGHTS ``model hooke`` uses k_t = k_n
unless ``ktToKnUser on``, which gives 2/7: ``normal_model_hooke.h``)."""
SQRT_5_6 = math.sqrt(5.0 / 6.0)
ENGINES = ("liggghts", "lammps")
LEVER_ARM_RULES = ("contact", "rigid", "slip-rigid")


# ----------------------------------------------------------------------------- scalar kernels
def sphere_inertia(mass: float, radius: float) -> float:
    """Moment of inertia of a solid sphere, I = 2/5 m R^2 (kg m^2)."""
    return 0.4 * mass * radius * radius


def lever_arm(radius: float, overlap: float, rule: int) -> float:
    """Arm of the torque (m): R - delta/2 (CONTACT, SLIP_RIGID) or R (RIGID)."""
    if rule == LEVER_RIGID:
        return radius
    return radius - 0.5 * overlap


def slip_arm(radius: float, overlap: float, rule: int) -> float:
    """Arm of the spin in the slip velocity w (m): R - delta/2 (CONTACT) or R (RIGID, SLIP_RIGID)."""
    if rule == LEVER_CONTACT:
        return radius - 0.5 * overlap
    return radius


def slip_velocity(tangential_velocity: float, spin_a: float, spin_b: float, arm_a: float, arm_b: float) -> float:
    """w = u + omega_a L_a + omega_b L_b (m/s): a's contact point relative to b's, along +y.

    For a wall pass spin_b = 0."""
    return tangential_velocity + spin_a * arm_a + spin_b * arm_b


def tangential_stiffness(stiffness_coefficient: float, stiffness_exponent: float, overlap: float) -> float:
    """k_t = k_t0 delta^a (N/m); a = 1/2 for Mindlin (k_t0 = 8 G* sqrt(R*)), 0 for linear."""
    if overlap <= 0.0:
        return 0.0
    return stiffness_coefficient * overlap**stiffness_exponent


def tangential_damping(damping_coefficient: float, damping_exponent: float, overlap: float) -> float:
    """gamma_t = g_t0 delta^b (N s/m); b = 1/4 for Hertz, 0 for linear."""
    if overlap <= 0.0:
        return 0.0
    return damping_coefficient * overlap**damping_exponent


def coulomb_limit(friction: float, normal_force: float) -> float:
    """mu |F_n| (N): both engines take the absolute value of the total normal force, so a
    tensile (damping-dominated) normal force still allows friction."""
    return friction * abs(normal_force)


def sticking_force(history: float, slip: float, stiffness: float, damping: float) -> float:
    """T = -k_t xi - gamma_t w (N): the tangential force while the contact sticks."""
    return -stiffness * history - damping * slip


def history_step(history: float, slip: float, dt: float, stiffness: float, damping: float, limit: float,
                 cap_rule: int) -> tuple[float, float]:
    """One engine step of the history and the force: returns (xi_new, F_t).

    xi += w dt, then the Coulomb cap of ``cap_rule`` (see the module docstring) with ``limit`` =
    :func:`coulomb_limit` (passed in, so that no function here calls another: each compiles alone).
    Planar: xi and w are along y; the engines' projection of xi onto the new tangent plane is a
    no-op here. Above the cap with xi = 0 the force is 0 (both engines). Written without branches
    (every candidate computed, then selected) so that the compiled kernel's lane loop vectorises.
    """
    xi = history + slip * dt
    elastic = -stiffness * xi
    trial = elastic - damping * slip
    total = cap_rule == CAP_TOTAL
    capped = trial if total else elastic  # what the rule compares with the limit
    f_cap = math.copysign(limit, capped)
    xi_cap = -(f_cap + (damping * slip if total else 0.0)) / (stiffness if stiffness != 0.0 else 1.0)
    over = abs(capped) > limit
    live = xi != 0.0
    return ((xi_cap if live else 0.0) if over else xi), ((f_cap if live else 0.0) if over else trial)


def torques(tangential_force: float, arm_a: float, arm_b: float) -> tuple[float, float]:
    """(tau_a, tau_b) about +z (N m) of the tangential force F_t on a (-F_t on b): L_a F_t, L_b F_t."""
    return arm_a * tangential_force, arm_b * tangential_force


# ----------------------------------------------------------------------------- constants
@dataclass(frozen=True)
class TangentialConstants:
    """Numbers of the tangential law of one pair (SI).

    k_t = stiffness_coefficient * delta**stiffness_exponent (N/m),
    gamma_t = damping_coefficient * delta**damping_exponent (N s/m), friction mu,
    cap_rule CAP_ELASTIC (LIGGGHTS) or CAP_TOTAL (LAMMPS), lever_arm_rule LEVER_CONTACT, LEVER_RIGID or
    LEVER_SLIP_RIGID, history_rule HISTORY_PROJECT (LIGGGHTS) or HISTORY_RESCALE (LAMMPS).
    """

    stiffness_coefficient: float
    stiffness_exponent: float
    damping_coefficient: float
    damping_exponent: float
    friction: float
    cap_rule: int
    lever_arm_rule: int
    engine: str
    model: str
    history_rule: int = HISTORY_PROJECT


def mindlin_coefficient(effective_shear_modulus: float) -> float:
    """8 G* (Pa): Mindlin's no-slip k_t per unit contact radius, k_t = 8 G* a with a = sqrt(R* delta)
    (Mindlin 1949; LIGGGHTS ``normal_model_hertz.h``; LAMMPS ``tangential mindlin`` takes this k_t)."""
    return 8.0 * effective_shear_modulus


def mindlin_stiffness(effective_shear_modulus: float, effective_radius: float, overlap):
    """k_t = 8 G* sqrt(R* delta) (N/m) at ``overlap`` delta (m; numpy-broadcasting)."""
    return mindlin_coefficient(effective_shear_modulus) * np.sqrt(effective_radius * np.asarray(overlap, dtype=float))


def tangential_constants(pair, normal, friction: float, *, engine: str = "liggghts",
                         tangential_damping_on: bool = True, stiffness_ratio: float | None = None,
                         damping_factor: float | None = None,
                         lever_arm_rule: str | None = None) -> TangentialConstants:
    """Tangential constants of ``pair`` (a :class:`demdt.Pair`) beside its normal ``normal``
    (:class:`demdt.laws.ContactConstants`), as ``engine`` builds them.

    Hertz normal law (Mindlin tangential, k_t = 8 G* sqrt(R* delta)):
      * ``liggghts`` (``model hertz tangential history``, ``normal_model_hertz.h``):
        gamma_t = 2 sqrt(5/6) zeta sqrt(m* k_t) = 2 sqrt(5/6) zeta sqrt(m* 8 G* sqrt(R*)) delta^(1/4),
        0 with ``tangential_damping off`` (``tangential_damping_on=False``); elastic cap.
      * ``lammps`` (``tangential mindlin NULL x_gamma,t mu``): gamma_t = x_gamma,t * the normal
        dashpot coefficient (``damping_factor``, default 1); total cap.
    Linear normal law (k_t = ratio K, ``stiffness_ratio`` default 2/7):
      * ``liggghts`` (``model hooke``): gamma_t = the normal C (``normal_model_hooke.h``: gammat = gamman);
      * ``lammps`` (``tangential linear_history``): gamma_t = x_gamma,t C; total cap.
    ``friction`` mu is the pair's coefficient (LIGGGHTS ``coefficientFriction`` matrix entry).
    ``lever_arm_rule`` ``contact``, ``rigid`` or ``slip-rigid`` (module docstring); default as the
    engine does it: ``contact`` for LIGGGHTS, ``slip-rigid`` for a LAMMPS sphere pair, ``rigid`` for
    a LAMMPS wall (22 Jul 2025, ``granular_model.cpp``; confirmed by running it, docs/oblique.md).
    """
    mu = check_real("friction", friction, low=0.0, low_open=False)
    check_choice("engine", engine, ENGINES)
    if lever_arm_rule is None:
        lever_arm_rule = "contact" if engine == "liggghts" else ("rigid" if pair.is_wall else "slip-rigid")
    check_choice("lever_arm_rule", lever_arm_rule, LEVER_ARM_RULES)
    lever = LEVER_ARM_RULES.index(lever_arm_rule)
    cap = CAP_ELASTIC if engine == "liggghts" else CAP_TOTAL
    history = HISTORY_PROJECT if engine == "liggghts" else HISTORY_RESCALE
    x_gamma = 1.0 if damping_factor is None else check_real("damping_factor", damping_factor, low=0.0,
                                                             low_open=False)
    if engine == "liggghts" and damping_factor is not None:
        raise DemdtInputError("damping_factor", damping_factor, "LIGGGHTS fixes the tangential damping; "
                              "use tangential_damping_on=False to switch it off")
    on = 1.0 if tangential_damping_on else 0.0
    if normal.law == "hertz-mindlin":
        if stiffness_ratio is not None:
            raise DemdtInputError("stiffness_ratio", stiffness_ratio,
                                  "applies to the linear law; Mindlin uses k_t = 8 G* sqrt(R* delta)")
        kt0 = mindlin_coefficient(pair.effective_shear_modulus) * math.sqrt(pair.effective_radius)
        if engine == "liggghts":
            gt0 = on * 2.0 * SQRT_5_6 * normal.damping_ratio * math.sqrt(pair.effective_mass * kt0)
        else:
            gt0 = on * x_gamma * normal.damping
        return TangentialConstants(kt0, 0.5, gt0, 0.25, mu, cap, lever, engine, "mindlin", history)
    if normal.law == "linear":
        ratio = LINEAR_STIFFNESS_RATIO if stiffness_ratio is None else check_real(
            "stiffness_ratio", stiffness_ratio, low=0.0)
        gt0 = on * x_gamma * normal.damping
        return TangentialConstants(ratio * normal.stiffness, 0.0, gt0, 0.0, mu, cap, lever, engine,
                                   "linear-history", history)
    raise DemdtInputError("law", normal.law, "hertz-mindlin or linear")
