"""Velocity Verlet as LIGGGHTS and LAMMPS ``fix nve/sphere`` step it, the pair force computed between
the two half kicks: v_half = v + h/2 a;  x' = x + h v_half;  a' = a(x', v_half) (the dashpot sees the
half-step velocity);  v' = v_half + h/2 a'. Spins likewise: omega_half = omega + h/2 T/I with
I = 2/5 m R^2, and omega' = omega_half + h/2 T'/I, T' the torque of the force at (x', v_half,
omega_half) (LIGGGHTS-PUBLIC ``fix_nve_sphere.cpp``: ``initial_integrate`` kicks v and omega with
dtf/m and dtf/(0.4 m r^2), drifts x; ``final_integrate`` kicks both again; LAMMPS' ``fix nve/sphere``
is the same). The force at t = 0 is computed once before the first step (the engines' ``setup``,
:func:`demdt.kernels.lane.start`). Order within a step, as in the engines: half kick, drift, then
the contact: kinematics at the new positions, the history carried onto the new tangent and
incremented by w h, the Coulomb cap (:func:`demdt.laws.kernel.contact_force`), then the half kick.
"""

from __future__ import annotations

import numpy as np

from ..kernels.jit import inline
from ..kernels.lane import carried_history, drift, keep, kick, kinematics, overlap
from ..kernels.state import DT, FN, INV_MA, INV_MB, OVERLAP, VA, VB, XA, XB
from ..laws.kernel import contact_force
from ._stability import spectral_limit

NAME, CODE, ORDER = "velocity-verlet", 2, 2
ENGINES = "LIGGGHTS, LAMMPS (fix nve/sphere)"
DESCRIPTION = "half kick, drift, force with half-step velocity, half kick"


@inline
def step(law, no_tension, oblique, turning, s, p, j):
    """One step of lane ``j``; returns (overlap after the step, normal force evaluated in it). Uses
    the forces left in the FN..NY rows by the previous step (or the lane start) and leaves the new
    ones there; the tangential history advances over h with the half-step slip velocity."""
    h = p[DT, j]
    hh = 0.5 * h
    if oblique:
        kick(s, p, j, hh, turning)
        drift(s, j, h, turning)
        d, rate, w, nx, ny = kinematics(s, p, j, turning)
        fn, ft, ta, tb, xi = contact_force(law, no_tension, True, p, j, d, rate,
                                           carried_history(s, p, j, nx, ny, turning), w, h)
        keep(s, j, d, fn, ft, ta, tb, xi, nx, ny, turning)
        kick(s, p, j, hh, turning)
        return d, fn
    ima, imb = p[INV_MA, j], p[INV_MB, j]
    f = s[FN, j]
    vah = s[VA, j] - hh * f * ima
    vbh = s[VB, j] + hh * f * imb
    xa = s[XA, j] + h * vah
    xb = s[XB, j] + h * vbh
    d = overlap(p, j, xa, xb)
    fn = contact_force(law, no_tension, False, p, j, d, vah - vbh, 0.0, 0.0, h)[0]
    s[VA, j] = vah - hh * fn * ima
    s[VB, j] = vbh + hh * fn * imb
    s[XA, j], s[XB, j], s[OVERLAP, j], s[FN, j] = xa, xb, d, fn
    return d, fn


@inline
def state_force(law, no_tension, turning, s, p, j):
    """The normal force at the current state as this scheme computed it: F(x, v_half) (N)."""
    return s[FN, j]


def amplification_matrix(h_omega: float, damping_ratio: float) -> np.ndarray:
    """One step on y'' = -y - 2 zeta y' (time in 1/omega) in the state (y_n, u_n = v_(n-1/2)): with the
    dashpot fed the half-step velocity the step reads u' = u + h(-y - 2 zeta u), y' = y + h u'
    (the leapfrog map; tests/test_collide checks the kernel against it)."""
    h, z = h_omega, damping_ratio
    return np.array([[1.0 - h * h, h * (1.0 - 2 * z * h)], [-h, 1.0 - 2 * z * h]])


def stability_limit(omega_n: float, damping_ratio: float, stiffness_ratio: float = 0.0,
                    tangential_damping_ratio: float | None = None) -> float:
    """Largest step (s) for which no mode grows (spectral radius of :func:`amplification_matrix` <= 1,
    bisection to 1e-12), the minimum over the modes (see ``_stability.modes``); undamped: 2/omega."""
    return spectral_limit(amplification_matrix, omega_n, damping_ratio, stiffness_ratio, tangential_damping_ratio)
