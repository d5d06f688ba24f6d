"""Tools every integrator's stability analysis uses (each scheme's module owns its own analysis).

Linearised contact in the sticking regime: two decoupled damped oscillators, the normal mode
(omega_n, zeta_n) and the tangential-rotational mode of the contact point. For solid spheres
(I = 2/5 m R^2) the contact point's tangential mobility is sum_i (1/m_i + R_i^2/I_i) = 3.5 / m*, so

    omega_t^2 / omega_n^2 = TANGENTIAL_MODE_FACTOR * k_t / k_n,   TANGENTIAL_MODE_FACTOR = 3.5

(the same for sphere-wall and any two spheres: both bodies' terms carry the factor 1 + 5/2).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import check_real

TANGENTIAL_MODE_FACTOR = 3.5


def modes(omega_n: float, damping_ratio: float, stiffness_ratio: float = 0.0,
          tangential_damping_ratio: float | None = None) -> list[tuple[float, float]]:
    """The linearised contact's modes [(omega (rad/s), damping ratio), ...]: the normal one, and the
    tangential-rotational one when ``stiffness_ratio`` = k_t/k_n > 0 (its damping ratio defaults to
    the normal one)."""
    r = check_real("stiffness_ratio", stiffness_ratio, low=0.0, low_open=False)
    out = [(float(omega_n), float(damping_ratio))]
    if r > 0.0:
        zt = damping_ratio if tangential_damping_ratio is None else tangential_damping_ratio
        out.append((float(omega_n) * math.sqrt(TANGENTIAL_MODE_FACTOR * r), float(zt)))
    return out


def spectral_radius(matrix: np.ndarray) -> float:
    return float(max(abs(np.linalg.eigvals(matrix))))


def largest_stable_step(matrix_of_h, omega: float) -> float:
    """Largest h (s) with spectral radius of ``matrix_of_h(h omega)`` <= 1, by bisection to 1e-12
    relative (inf if stable up to h omega = 1e6)."""
    lo, hi = 0.0, 4.0
    while spectral_radius(matrix_of_h(hi)) <= 1.0:
        hi *= 2.0
        if hi > 1e6:
            return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if spectral_radius(matrix_of_h(mid)) <= 1.0 + 1e-13:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * hi:
            break
    return lo / omega


def spectral_limit(amplification_matrix, omega_n: float, damping_ratio: float, stiffness_ratio: float = 0.0,
                   tangential_damping_ratio: float | None = None) -> float:
    """Largest step (s) for which no mode (:func:`modes`) grows under a scheme's
    ``amplification_matrix(h omega, zeta)``: the minimum over the modes of :func:`largest_stable_step`."""
    return min(largest_stable_step(lambda hw, z=z: amplification_matrix(hw, z), w)
               for w, z in modes(omega_n, damping_ratio, stiffness_ratio, tangential_damping_ratio))
