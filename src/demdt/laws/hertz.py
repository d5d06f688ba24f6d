"""Hertz-Mindlin normal contact law (paper eqs 13-18; Johnson 1985; LIGGGHTS ``model hertz``).

Force on the pair along the normal, repulsive positive (delta overlap in m, delta_dot in m/s,
positive while approaching):

    F = k_H delta^(3/2) + c_H delta^(1/4) delta_dot,    k_H = 4/3 E* sqrt(R*)

The elastic part is (4/3) E* sqrt(R* delta) delta (eq 13 times delta). The dashpot is paper
eq 14, C = zeta sqrt(5 m* K_n) with K_n = 4/3 E* sqrt(R* delta) — identical to LIGGGHTS'
gamma_n = 2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta) — so that

    c_H = sqrt(5) zeta sqrt(m* k_H),       zeta from e by eq 10.

Scaling. With T = (m*/(k_H sqrt(v)))^(2/5) and delta = v T y, t = T s the collision is
y'' = -y^(3/2) - sqrt(5) zeta y^(1/4) y', y(0) = 0, y'(0) = 1: e depends on zeta only, and the
duration, maximum overlap and peak force scale as T, v T and m* v / T. With tension allowed
this damping gives exactly the input e (checked to 1e-10 by a DOP853 solve in the tests).

Contact times:
  * exact Hertz duration (e -> 1): t_c = 2.94327 delta_max / v, delta_max = (5 m* v^2/(4 k_H))^(2/5),
    2.94327 = 2 sqrt(pi) Gamma(7/5)/Gamma(9/10);
  * the paper's printed eqs 17-18 (separately named, ``paper_eq17_contact_time``):
    dT = 2.9432 (25 m^2 gamma / (64 V))^(1/5), gamma = 9/(16 R) ((1 - nu)/G)^2 with the mass m and
    radius R of one sphere; for identical spheres it is 2^(-1/5) = 0.871 times the exact duration.
  * the Rayleigh time (eq 12) is on ``Pair.rayleigh_time``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import DemdtInputError, check_real
from ..kernels.jit import leaf
from ..kernels.state import C_N, C_T, K_N, K_T
from ..model.materials import check_restitution
from ._damping import damping_ratio_from_restitution

NAME = "hertz-mindlin"
PAPER_EQ17_CONSTANT = 2.9432  # as printed in the paper's eq 17
HERTZ_DURATION_CONSTANT = 2.0 * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9)  # 2.943275...
SQRT5 = math.sqrt(5.0)


def force(overlap, overlap_rate, hertz_coefficient, damping_coefficient, no_tension=False):
    """F = k_H delta^(3/2) + c_H delta^(1/4) delta_dot for delta > 0, else 0 (N).

    Pure, numpy-broadcasting; clamped at >= 0 if ``no_tension``. hertz_coefficient k_H in
    N/m^(3/2), damping_coefficient c_H in N s/m^(5/4).
    """
    d = np.asarray(overlap, dtype=float)
    dp = np.maximum(d, 0.0)
    f = hertz_coefficient * dp**1.5 + damping_coefficient * dp**0.25 * np.asarray(overlap_rate, dtype=float)
    if no_tension:
        f = np.maximum(f, 0.0)
    return np.where(d > 0.0, f, 0.0)


@leaf
def kernel_force(no_tension, p, j, overlap, overlap_rate):
    """Compiled contact of lane ``j`` (constants k_H in row K_N, c_H in row C_N, the tangential
    coefficients in K_T, C_T of ``p``, see :mod:`demdt.kernels.state`): returns (F_n, k_t, gamma_t).

    F_n as :func:`force`, with delta^(3/2) = delta sqrt(delta) and delta^(1/4) = sqrt(sqrt(delta));
    the tangential stiffness and damping of the Mindlin law at this overlap, k_t = K_T delta^(1/2),
    gamma_t = C_T delta^(1/4) (:func:`demdt.laws.tangential.tangential_stiffness` and
    ``tangential_damping`` with the exponents ``tangential_constants`` gives Mindlin), 0 out of contact.
    """
    dp = max(overlap, 0.0)
    s = math.sqrt(dp)
    q = math.sqrt(s)
    f = p[K_N, j] * dp * s + p[C_N, j] * q * overlap_rate
    f = max(f, 0.0) if no_tension else f
    return (f if overlap > 0.0 else 0.0), p[K_T, j] * s, p[C_T, j] * q


def hertz_coefficient(effective_youngs_modulus: float, effective_radius: float) -> float:
    """k_H = 4/3 E* sqrt(R*), N/m^(3/2)."""
    return 4.0 / 3.0 * effective_youngs_modulus * math.sqrt(effective_radius)


def normal_stiffness(effective_youngs_modulus: float, effective_radius: float, overlap: float) -> float:
    """K_n = 4/3 E* sqrt(R* delta) (eq 13), N/m: the secant stiffness F_el/delta."""
    return 4.0 / 3.0 * effective_youngs_modulus * math.sqrt(effective_radius * overlap)


def tangent_stiffness(hertz_coefficient_value: float, overlap: float) -> float:
    """dF_el/d(delta) = 3/2 k_H sqrt(delta), N/m: the stiffness a small disturbance at ``overlap`` (m) feels."""
    return 1.5 * hertz_coefficient_value * math.sqrt(overlap)


def damping_coefficient(damping_ratio: float, effective_mass: float, hertz_coefficient_value: float) -> float:
    """c_H = sqrt(5) zeta sqrt(m* k_H), so that c_H delta^(1/4) = zeta sqrt(5 m* K_n) (eq 14)."""
    return SQRT5 * damping_ratio * math.sqrt(effective_mass * hertz_coefficient_value)


def time_scale(effective_mass: float, hertz_coefficient_value: float, velocity: float) -> float:
    """T = (m*/(k_H sqrt(v)))^(2/5), s: the natural time unit of a Hertz collision at speed v."""
    return (effective_mass / (hertz_coefficient_value * math.sqrt(velocity))) ** 0.4


def max_overlap_elastic(effective_mass: float, hertz_coefficient_value: float, velocity: float) -> float:
    """delta_max = (5 m* v^2 / (4 k_H))^(2/5), m (energy balance, no damping)."""
    return (5.0 * effective_mass * velocity**2 / (4.0 * hertz_coefficient_value)) ** 0.4


def contact_time(effective_mass: float, hertz_coefficient_value: float, velocity: float) -> float:
    """Exact elastic Hertz duration 2.94327 delta_max / v, s."""
    return HERTZ_DURATION_CONSTANT * max_overlap_elastic(effective_mass, hertz_coefficient_value, velocity) / velocity


def hertz_coefficient_from_contact_time(contact_time_s: float, effective_mass: float, velocity: float) -> float:
    """Inverse of :func:`contact_time`: the k_H (N/m^(3/2)) giving that duration at speed v."""
    t = check_real("contact_time", contact_time_s, low=0.0)
    dmax = t * velocity / HERTZ_DURATION_CONSTANT
    return 5.0 * effective_mass * velocity**2 / (4.0 * dmax**2.5)


def paper_eq17_contact_time(mass: float, radius: float, shear_modulus: float, poisson_ratio: float,
                            velocity: float) -> float:
    """The paper's eqs 17-18 as printed (s): 2.9432 (25 m^2 gamma/(64 V))^(1/5), gamma = 9/(16R)((1-nu)/G)^2.

    ``mass`` and ``radius`` are one sphere's (not m*, R*): for identical spheres this is
    2^(-1/5) times the exact Hertz duration.
    """
    gamma = 9.0 / (16.0 * radius) * ((1.0 - poisson_ratio) / shear_modulus) ** 2
    return PAPER_EQ17_CONSTANT * (25.0 * mass**2 * gamma / (64.0 * velocity)) ** 0.2


# --------------------------------------------------------------------------- continuous solution
def continuous_solution(damping_ratio: float, no_tension: bool) -> tuple[float, float, float, float]:
    """Dimensionless dt -> 0 collision: (e, duration/T, max overlap/(v T), peak force/(m* v/T)).

    Solved with scipy's DOP853 at rtol 1e-12 from y = 0, y' = 1; the contact ends at y = 0
    (tension allowed) or where the force y^(3/2) + sqrt5 zeta y^(1/4) y' reaches 0 (no tension).
    """
    return _solve(float(damping_ratio), bool(no_tension))[:4]


def overlap_duration(damping_ratio: float, no_tension: bool) -> float:
    """Dimensionless time until the overlap is back to 0 (what the kernel and the engines measure).

    Equal to the force duration with tension allowed; with no tension the force vanishes at
    y_end > 0 and the spheres then drift apart force-free for y_end / e more.
    """
    e, tau, _, _, y_end = _solve(float(damping_ratio), bool(no_tension))
    return tau + (y_end / e if no_tension and y_end > 0.0 else 0.0)


@lru_cache(maxsize=4096)
def _solve(damping_ratio: float, no_tension: bool) -> tuple[float, float, float, float, float]:
    from scipy.integrate import solve_ivp

    z = float(damping_ratio)
    c = SQRT5 * z

    def rhs(_t, s):
        y, yd = s
        yp = y if y > 0.0 else 0.0
        f = yp * math.sqrt(yp) + c * math.sqrt(math.sqrt(yp)) * yd
        if no_tension and f < 0.0:
            f = 0.0
        return (yd, -f)

    def end_overlap(_t, s):
        return s[0]

    def end_force(_t, s):
        y = s[0] if s[0] > 0.0 else 0.0
        return y ** 1.25 + c * s[1]

    # at zeta = 0 the force never turns negative: the clamp is inert and the contact ends at y = 0
    end = end_force if (no_tension and c > 0.0) else end_overlap
    end.terminal = True
    end.direction = -1

    def peak(_t, s):  # force maximum: dF/dt = 0, used only to locate the peak precisely
        y = s[0] if s[0] > 0.0 else 0.0
        yd = s[1]
        f = y * math.sqrt(y) + c * y**0.25 * yd
        ydd = -f
        if y <= 0.0:
            return 1.0
        return 1.5 * math.sqrt(y) * yd + c * (0.25 * y**-0.75 * yd * yd + y**0.25 * ydd)

    peak.direction = -1
    # start slightly inside contact with the series solution y ~ t to avoid the y^(-3/4) singularity
    t0 = 1e-9
    sol = solve_ivp(rhs, (t0, 50.0), (t0, 1.0), method="DOP853", rtol=1e-12, atol=1e-15,
                    events=(end, peak), dense_output=False)
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise RuntimeError(f"Hertz reference solve did not end the contact (zeta={z}): {sol.message}")
    t_end = sol.t_events[0][0]
    e = -sol.y_events[0][0][1]
    y_max = float(np.max(sol.y[0]))
    # the maximum overlap is where y' = 0; refine from the dense steps with a quadratic is overkill:
    # DOP853 steps are small but we evaluate the energy-consistent maximum by a second short solve
    yd = sol.y[1]
    k = int(np.argmax(sol.y[0]))
    y_max = _refine_max(rhs, sol.t[max(k - 1, 0)], sol.y[:, max(k - 1, 0)], sol.t[min(k + 1, len(sol.t) - 1)], lambda s: s[1])
    if len(sol.t_events[1]):
        f_peak = max(_force_dimless(s, c) for s in sol.y_events[1])
    else:
        f_peak = float(np.max([_force_dimless(s, c) for s in sol.y.T]))
    del yd
    return float(e), float(t_end), float(y_max), float(f_peak), float(sol.y_events[0][0][0])


def _force_dimless(s, c):
    y = max(s[0], 0.0)
    return y * math.sqrt(y) + c * y**0.25 * s[1]


def _refine_max(rhs, ta, sa, tb, crossing):
    from scipy.integrate import solve_ivp

    def ev(_t, s):
        return crossing(s)

    ev.terminal = True
    ev.direction = -1
    sol = solve_ivp(rhs, (ta, tb + (tb - ta) + 1e-12), sa, method="DOP853", rtol=1e-13, atol=1e-16, events=ev)
    if len(sol.t_events[0]):
        return float(sol.y_events[0][0][0])
    return float(np.max(sol.y[0]))


def restitution_continuous(damping_ratio_value: float, no_tension: bool) -> float:
    """The dt -> 0 coefficient of restitution for a damping ratio (numerical, DOP853)."""
    return continuous_solution(float(damping_ratio_value), bool(no_tension))[0]


@lru_cache(maxsize=1024)
def damping_ratio_calibrated(restitution: float, no_tension: bool) -> float:
    """zeta whose dt -> 0 e equals ``restitution`` (Brent on the DOP853 solution, |e error| < 1e-10).

    With tension allowed this equals eq 10; with the no-tension clamp it is larger.
    """
    from scipy.optimize import brentq

    e = check_restitution(restitution)
    if e == 1.0:
        return 0.0
    z0 = damping_ratio_from_restitution(e)
    if not no_tension:
        return z0
    lo, hi = z0, max(2.0 * z0, 0.05)
    while restitution_continuous(hi, True) > e:
        lo, hi = hi, hi * 2.0
        if hi > 1e6:
            raise DemdtInputError("restitution", e, "too small to reach with a no-tension Hertz dashpot")
    return brentq(lambda z: restitution_continuous(z, True) - e, lo, hi, xtol=1e-14, rtol=1e-13)


def damping_ratio(restitution: float, no_tension: bool, damping: str) -> float:
    """Eq 10 (``formula``, what engines do) or the calibrated zeta (``calibrated``)."""
    if damping == "calibrated":
        return damping_ratio_calibrated(float(restitution), bool(no_tension))
    return damping_ratio_from_restitution(restitution)
