"""Symplectic (semi-implicit) Euler: v first, then x with the new v,
v' = v + h a(x, v);  x' = x + h v'. ESyS-Particle, many in-house DEM codes. Spins as the velocities:
omega' = omega + h T(x, v, omega)/I, I = 2/5 m R^2 (the torque of the same start-of-step force). The
tangential history advances over h with the start-of-step slip velocity and is capped before the
force is applied (the engines' "increment, then cap")."""

from __future__ import annotations

import numpy as np

from ..kernels.jit import inline
from ..kernels.lane import carried_history, current_overlap, drift, keep, kick, kinematics, overlap
from ..kernels.state import DT, FN, INV_MA, INV_MB, OVERLAP, VA, VB, XA, XB
from ..laws.kernel import contact_force
from ._stability import spectral_limit

NAME, CODE, ORDER = "symplectic-euler", 1, 1
ENGINES = "ESyS-Particle, many in-house codes"
DESCRIPTION = "v first, then x with the new v"


@inline
def step(law, no_tension, oblique, turning, s, p, j):
    """One step of lane ``j``; returns (overlap after the step, normal force applied in it). The force
    (and the tangential history, over h) is evaluated at the start-of-step state and left in the
    FN..NY rows."""
    h = p[DT, j]
    if oblique:
        d0, rate, w, nx, ny = kinematics(s, p, j, turning)
        fn, ft, ta, tb, xi = contact_force(law, no_tension, True, p, j, d0, rate,
                                           carried_history(s, p, j, nx, ny, turning), w, h)
        keep(s, j, d0, fn, ft, ta, tb, xi, nx, ny, turning)
        kick(s, p, j, h, turning)
        drift(s, j, h, turning)
        d = current_overlap(s, p, j, turning)
        s[OVERLAP, j] = d
        return d, fn
    ima, imb = p[INV_MA, j], p[INV_MB, j]
    fn = contact_force(law, no_tension, False, p, j, s[OVERLAP, j], s[VA, j] - s[VB, j], 0.0, 0.0, h)[0]
    va = s[VA, j] - h * fn * ima
    vb = s[VB, j] + h * fn * imb
    xa = s[XA, j] + h * va
    xb = s[XB, j] + h * vb
    d = overlap(p, j, xa, xb)
    s[VA, j], s[VB, j], s[XA, j], s[XB, j], s[OVERLAP, j], s[FN, j] = va, vb, xa, xb, d, fn
    return d, fn


@inline
def state_force(law, no_tension, turning, s, p, j):
    """The normal force at the current state as this scheme's next step sees it: F(x, v) (N)."""
    d, rate, w, nx, ny = kinematics(s, p, j, turning)
    return contact_force(law, no_tension, False, p, j, d, rate, 0.0, 0.0, 0.0)[0]


def amplification_matrix(h_omega: float, damping_ratio: float) -> np.ndarray:
    """One step on y'' = -y - 2 zeta y' (time in 1/omega), state (y, y'):
    v' = v + h(-y - 2 zeta v), y' = y + h v'."""
    h, z = h_omega, damping_ratio
    return np.array([[1.0 - h * h, h * (1.0 - 2 * z * h)], [-h, 1.0 - 2 * z * h]])


def stability_limit(omega_n: float, damping_ratio: float, stiffness_ratio: float = 0.0,
                    tangential_damping_ratio: float | None = None) -> float:
    """Largest step (s) for which no mode grows (spectral radius of :func:`amplification_matrix` <= 1,
    bisection to 1e-12), the minimum over the modes (see ``_stability.modes``); undamped: 2/omega."""
    return spectral_limit(amplification_matrix, omega_n, damping_ratio, stiffness_ratio, tangential_damping_ratio)
