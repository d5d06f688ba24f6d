"""Contact-law registry: ``get_law(name)`` for ``"linear"`` and ``"hertz-mindlin"``.

Each law object turns a frozen :class:`demdt.Pair` into frozen :class:`ContactConstants`
(the only numbers the compiled kernel needs), and gives the law's contact time and its
continuous-time (dt -> 0) collision. The formulas live in one module per law
(``linear.py``, ``hertz.py``); nothing here re-derives them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DemdtInputError, check_choice, check_real
from ..model.pair import Pair
from . import hertz, linear
from ._damping import damping_ratio_from_restitution
from .kernel import HERTZ, LINEAR
from .tangential import LINEAR_STIFFNESS_RATIO, mindlin_coefficient, mindlin_stiffness

DAMPING_RULES = ("formula", "calibrated")
"""``formula``: zeta from e by eq 10, as LIGGGHTS/LAMMPS/EDEM do. ``calibrated``: zeta chosen so the
dt -> 0 collision of this law and end-of-contact option reproduces the input e exactly
(differs from ``formula`` only with ``no_tension``)."""


@dataclass(frozen=True)
class ContactConstants:
    """Per-pair law constants, validated and frozen; all the kernel needs besides masses.

    stiffness: K (N/m, linear) or k_H = 4/3 E* sqrt(R*) (N/m^1.5, Hertz).
    damping: C = 2 zeta sqrt(m* K) (N s/m) or c_H = sqrt5 zeta sqrt(m* k_H) (N s/m^1.25).
    """

    law: str
    law_code: int
    stiffness: float
    damping: float
    damping_ratio: float
    no_tension: bool
    damping_rule: str
    stiffness_rule: str
    restitution: float


@dataclass(frozen=True)
class ContinuousCollision:
    """The dt -> 0 collision of a pair at one speed (SI): the reference for every error metric."""

    restitution: float
    contact_duration: float
    max_overlap: float
    peak_force: float


class _Law:
    """A contact law: its constants from a pair, contact time and continuous (dt -> 0) collision.

    code: the law's code for the compiled force function (:mod:`demdt.laws.kernel`).
    paper_dt_basis: the contact time the paper normalises dt by for this law (``rayleigh``, or
    ``eq17``: its eq 17 as printed).

    The facts that callers ask instead of comparing law names (docs/design.md, the law registry):
    ``takes_stiffness``, ``tangential_stiffness_ratio``, the LIGGGHTS and LAMMPS model keywords
    (``liggghts_model``, ``liggghts_stiffness_model``, ``lammps_normal``, ``lammps_tangential``) and the
    methods :meth:`undamped_contact_time`, :meth:`static_stiffnesses`,
    :meth:`lammps_normal_coefficients`, :meth:`lammps_tangential_stiffness`.
    """

    name: str = ""
    code: int = -1
    module = None
    paper_dt_basis: str = ""
    takes_stiffness: bool = False
    """True: the normal stiffness is an input of the law, an explicit K (N/m) or a stiffness rule
    (:data:`demdt.laws.linear.STIFFNESS_RULES`: ``liggghts``, K from a characteristic velocity V (m/s),
    or ``rayleigh``); False: it follows from the materials (E*, R*) and the law takes no stiffness,
    stiffness rule or characteristic velocity."""
    tangential_stiffness_ratio: float | None = None
    """The default k_t/k_n where the law's tangential stiffness is a settable multiple of its normal one
    (linear: 2/7, :data:`demdt.laws.tangential.LINEAR_STIFFNESS_RATIO`); None where k_t follows from the
    materials (Mindlin: k_t = 8 G* sqrt(R* delta)) and no ratio applies."""
    liggghts_model: str = ""
    """LIGGGHTS 3.8 ``pair_style gran model NAME`` with which the engine forms this law's stiffness itself
    (manual, ``gran_model_hooke.html``: ``hooke``, k_n from ``characteristicVelocity``;
    ``gran_model_hertz.html``: ``hertz``, from Young's moduli, Poisson ratios and radii)."""
    liggghts_stiffness_model: str | None = None
    """The LIGGGHTS model that takes an explicit stiffness instead (``hooke/stiffness``: ``kn``, ``kt`` and,
    with ``absolute_damping on``, ``gamman_abs``, ``gammat_abs`` as per-type-pair properties; manual
    ``gran_model_hooke_stiffness.html``); None where the law takes no stiffness."""
    lammps_normal: str = ""
    """LAMMPS ``pair_style granular`` normal model keyword (manual ``pair_granular.html``): ``hooke k_n eta_n``
    or ``hertz/material E eta_n nu``; the coefficients are :meth:`lammps_normal_coefficients`."""
    lammps_tangential: str = ""
    """LAMMPS ``pair_style granular`` tangential model keyword (``tangential NAME k_t x_gamma,t mu_s``):
    ``linear_history`` (F_t from k_t xi) or ``mindlin`` (k_t times the contact radius a); k_t is
    :meth:`lammps_tangential_stiffness`."""

    def speed_dependent_constants(self, stiffness=None, stiffness_rule=None) -> bool:
        """Whether the constants depend on the characteristic velocity (then a batch prepares them
        once per pair and speed, else once per pair)."""
        return False

    def contact_times(self, effective_mass, constants, constants_index, velocity):
        """The contact time (s) of every case of a batch: ``effective_mass`` and ``velocity`` per case,
        ``constants`` the batch's distinct ContactConstants, ``constants_index`` each case's."""
        raise NotImplementedError

    def contact_time(self, pair: Pair, constants: ContactConstants, velocity: float) -> float:
        raise NotImplementedError

    def continuous(self, pair: Pair, constants: ContactConstants, velocity: float) -> ContinuousCollision:
        raise NotImplementedError

    def max_tangent_stiffness(self, pair: Pair, constants: ContactConstants, velocity: float) -> float:
        """Largest dF/d(delta) met in the collision (N/m), for stability limits."""
        raise NotImplementedError

    def liggghts_model_for(self, stiffness_given: bool) -> str:
        """The LIGGGHTS ``model`` of this law: :attr:`liggghts_stiffness_model` for an explicit stiffness,
        else :attr:`liggghts_model`."""
        if not stiffness_given:
            return self.liggghts_model
        if self.liggghts_stiffness_model is None:
            raise DemdtInputError("stiffness", "given", f"the {self.name} law takes no stiffness")
        return self.liggghts_stiffness_model

    def undamped_contact_time(self, pair: Pair, velocity: float, stiffness: float | None = None) -> float:
        """The contact duration (s) of the undamped law at ``velocity`` (m/s); ``stiffness`` the K (N/m)
        of a law that takes one."""
        raise NotImplementedError

    def static_stiffnesses(self, pair: Pair, constants: ContactConstants, overlap: float,
                           tangential_ratio: float | None = None) -> tuple[float, float]:
        """(k_n, k_t) in N/m of a contact at rest at ``overlap`` (m): the normal tangent stiffness
        dF_el/d(delta) and the no-slip tangential stiffness; ``tangential_ratio`` k_t/k_n where the law
        has one (default :attr:`tangential_stiffness_ratio`)."""
        raise NotImplementedError

    def lammps_normal_coefficients(self, pair: Pair, stiffness: float | None = None) -> tuple[float, ...]:
        """The numbers after :attr:`lammps_normal` in LAMMPS for ``pair`` (``stiffness`` the K of a law that
        takes one); the damping is LAMMPS' ``damping coeff_restitution`` with eta_n = e."""
        raise NotImplementedError

    def lammps_tangential_stiffness(self, pair: Pair, stiffness: float | None = None,
                                    ratio: float | None = None) -> float:
        """The k_t after ``tangential`` :attr:`lammps_tangential` in LAMMPS for ``pair`` (``stiffness``
        and ``ratio`` k_t/K of a law that takes them)."""
        raise NotImplementedError

    def _ratio(self, tangential_ratio):
        if self.tangential_stiffness_ratio is None:
            if tangential_ratio is not None:
                raise DemdtInputError("tangential_ratio", tangential_ratio,
                                      f"applies to a law whose k_t is a multiple of k_n; the {self.name} law takes "
                                      "k_t from G*, R*")
            return None
        if tangential_ratio is None:
            return self.tangential_stiffness_ratio
        return check_real("tangential_ratio", tangential_ratio, low=0.0)

    @staticmethod
    def _check_rule(stiffness_rule):
        check_choice("stiffness_rule", stiffness_rule, linear.STIFFNESS_RULES[:2])

    def _zeta(self, pair, no_tension, damping):
        check_choice("damping", damping, DAMPING_RULES)
        return self.module.damping_ratio(pair.restitution, bool(no_tension), damping)


class LinearLaw(_Law):
    """Linear spring-dashpot (``linear``): see :mod:`demdt.laws.linear`."""

    name, code, module, paper_dt_basis = "linear", LINEAR, linear, "rayleigh"
    takes_stiffness = True
    tangential_stiffness_ratio = LINEAR_STIFFNESS_RATIO
    liggghts_model, liggghts_stiffness_model = "hooke", "hooke/stiffness"
    lammps_normal, lammps_tangential = "hooke", "linear_history"

    def undamped_contact_time(self, pair, velocity, stiffness=None):
        """pi sqrt(m*/K) (s), independent of the speed (:func:`demdt.laws.linear.contact_time`, zeta = 0)."""
        if stiffness is None:
            raise DemdtInputError("stiffness", None, "the linear law needs its stiffness K (N/m)")
        return linear.contact_time(pair.effective_mass, stiffness, 0.0)

    def static_stiffnesses(self, pair, constants, overlap, tangential_ratio=None):
        """(K, ratio K): the spring is linear, so at any overlap k_n = K and k_t = ratio K."""
        ratio = self._ratio(tangential_ratio)
        return constants.stiffness, ratio * constants.stiffness

    def lammps_normal_coefficients(self, pair, stiffness=None):
        """(K, e) of ``hooke k_n eta_n`` (N/m; eta_n = e with ``damping coeff_restitution``)."""
        if stiffness is None:
            raise DemdtInputError("stiffness", None, "the linear law needs its stiffness K (N/m)")
        return stiffness, pair.restitution

    def lammps_tangential_stiffness(self, pair, stiffness=None, ratio=None):
        """k_t = ratio K (N/m) of ``tangential linear_history k_t x_gamma,t mu``."""
        if stiffness is None or ratio is None:
            raise DemdtInputError("stiffness" if stiffness is None else "ratio", None,
                                  "the linear law's k_t = ratio K needs both")
        return ratio * stiffness

    def speed_dependent_constants(self, stiffness=None, stiffness_rule=None) -> bool:
        return stiffness is None and stiffness_rule == "liggghts"

    def contact_times(self, effective_mass, constants, constants_index, velocity):
        """Speed-independent: once per constants set (with the effective mass of its first case)."""
        first = [int(np.argmax(constants_index == j)) for j in range(len(constants))]
        return np.array([self._contact_time(effective_mass[i], q) for i, q in zip(first, constants)])[constants_index]

    def constants(self, pair: Pair, *, no_tension=False, damping="formula", stiffness=None,
                  stiffness_rule="liggghts", characteristic_velocity=None) -> ContactConstants:
        self._check_rule(stiffness_rule)
        zeta = self._zeta(pair, no_tension, damping)
        if stiffness is not None:
            k = check_real("stiffness", stiffness, low=0.0)
            rule = "explicit"
        else:
            rule = stiffness_rule
            if rule == "liggghts":
                if characteristic_velocity is None:
                    raise DemdtInputError("characteristic_velocity", None,
                                          "the liggghts stiffness rule needs a characteristic velocity (m/s) > 0")
                k = linear.stiffness_liggghts(pair.effective_mass, pair.effective_radius,
                                              pair.effective_youngs_modulus, characteristic_velocity)
            elif zeta < 1.0:  # rayleigh: contact time pi/omega_d equal to the Rayleigh time (with tension)
                k = linear.stiffness_from_contact_time(pair.rayleigh_time, pair.effective_mass, zeta)
            else:  # overdamped (calibrated no-tension, e < ~0.135): its actual duration tau sqrt(m*/K) = T_R
                tau = _linear_dimensionless(zeta, True)[1]
                k = pair.effective_mass * (tau / pair.rayleigh_time) ** 2
        c = linear.damping_coefficient(zeta, pair.effective_mass, k)
        return ContactConstants(self.name, self.code, k, c, zeta, bool(no_tension), damping, rule, pair.restitution)

    def contact_time(self, pair, constants, velocity=None):
        """pi/omega_d (s), independent of speed; for an overdamped no-tension dashpot (zeta >= 1, only
        reachable with ``damping="calibrated"``) the actual dt -> 0 duration instead."""
        return self._contact_time(pair.effective_mass, constants)

    @staticmethod
    def _contact_time(effective_mass, constants):
        if constants.damping_ratio >= 1.0:
            return _linear_dimensionless(constants.damping_ratio, True)[1] * math.sqrt(
                effective_mass / constants.stiffness)
        return linear.contact_time(effective_mass, constants.stiffness, constants.damping_ratio)

    def continuous(self, pair, constants, velocity):
        z = constants.damping_ratio
        t_unit = math.sqrt(pair.effective_mass / constants.stiffness)
        e, tau, ymax, fmax, y_end = _linear_dimensionless(z, constants.no_tension)
        if constants.no_tension:  # until the overlap is back to 0, as the kernel measures: force-free drift
            tau += y_end / e
        return ContinuousCollision(e, tau * t_unit, ymax * velocity * t_unit,
                                   fmax * velocity * math.sqrt(pair.effective_mass * constants.stiffness))

    def max_tangent_stiffness(self, pair, constants, velocity):
        return constants.stiffness


class HertzLaw(_Law):
    """Hertz-Mindlin normal law (``hertz-mindlin``): see :mod:`demdt.laws.hertz`."""

    name, code, module, paper_dt_basis = "hertz-mindlin", HERTZ, hertz, "eq17"
    liggghts_model = "hertz"
    lammps_normal, lammps_tangential = "hertz/material", "mindlin"

    def undamped_contact_time(self, pair, velocity, stiffness=None):
        """Exact elastic Hertz duration 2.94327 delta_max / v (s) with k_H = 4/3 E* sqrt(R*)."""
        if stiffness is not None:
            raise DemdtInputError("stiffness", stiffness, "the Hertz-Mindlin law takes its stiffness from E*, R*")
        k_h = hertz.hertz_coefficient(pair.effective_youngs_modulus, pair.effective_radius)
        return hertz.contact_time(pair.effective_mass, k_h, velocity)

    def static_stiffnesses(self, pair, constants, overlap, tangential_ratio=None):
        """(3/2 k_H sqrt(delta), 8 G* sqrt(R* delta)): the Hertz tangent stiffness
        (:func:`demdt.laws.hertz.tangent_stiffness`) and Mindlin's no-slip k_t
        (:func:`demdt.laws.tangential.mindlin_stiffness`; Mindlin 1949)."""
        self._ratio(tangential_ratio)
        return (hertz.tangent_stiffness(constants.stiffness, overlap),
                float(mindlin_stiffness(pair.effective_shear_modulus, pair.effective_radius, overlap)))

    def lammps_normal_coefficients(self, pair, stiffness=None):
        """(2 E*, e, 0) of ``hertz/material E eta_n nu``: LAMMPS forms E/(2(1 - nu^2)) from one material
        (``mix_stiffnessE``, docs/engines.md), so E = 2 E* and nu = 0 give the pair's own E*."""
        if stiffness is not None:
            raise DemdtInputError("stiffness", stiffness, "the Hertz-Mindlin law takes its stiffness from E*, R*")
        return 2.0 * pair.effective_youngs_modulus, pair.restitution, 0.0

    def lammps_tangential_stiffness(self, pair, stiffness=None, ratio=None):
        """k_t = 8 G* (Pa) of ``tangential mindlin k_t x_gamma,t mu``: LAMMPS multiplies it by the contact
        radius a = sqrt(R* delta) (:func:`demdt.laws.tangential.mindlin_coefficient`); given explicitly,
        as ``NULL`` would mix G from the one E, nu passed."""
        if ratio is not None:
            raise DemdtInputError("ratio", ratio, "applies to the linear law; Mindlin uses k_t = 8 G* sqrt(R* delta)")
        return mindlin_coefficient(pair.effective_shear_modulus)

    def contact_times(self, effective_mass, constants, constants_index, velocity):
        """Exact elastic Hertz duration of every case at its speed."""
        k = np.array([q.stiffness for q in constants])[constants_index]
        return hertz.contact_time(effective_mass, k, velocity)

    def constants(self, pair: Pair, *, no_tension=False, damping="formula", stiffness=None,
                  stiffness_rule=None, characteristic_velocity=None) -> ContactConstants:
        if stiffness is not None:
            raise DemdtInputError("stiffness", stiffness,
                                  "an explicit stiffness applies to the linear law only; Hertz uses E*, R*")
        if stiffness_rule is not None:
            self._check_rule(stiffness_rule)
        zeta = self._zeta(pair, no_tension, damping)
        k = hertz.hertz_coefficient(pair.effective_youngs_modulus, pair.effective_radius)
        c = hertz.damping_coefficient(zeta, pair.effective_mass, k)
        return ContactConstants(self.name, self.code, k, c, zeta, bool(no_tension), damping, "hertz", pair.restitution)

    def contact_time(self, pair, constants, velocity):
        """Exact elastic Hertz duration at ``velocity`` (s)."""
        return hertz.contact_time(pair.effective_mass, constants.stiffness, velocity)

    def continuous(self, pair, constants, velocity):
        e, _, ymax, fmax = hertz.continuous_solution(float(constants.damping_ratio), bool(constants.no_tension))
        tau = hertz.overlap_duration(float(constants.damping_ratio), bool(constants.no_tension))
        t_unit = hertz.time_scale(pair.effective_mass, constants.stiffness, velocity)
        return ContinuousCollision(e, tau * t_unit, ymax * velocity * t_unit, fmax * pair.effective_mass * velocity / t_unit)

    def max_tangent_stiffness(self, pair, constants, velocity):
        dmax = hertz.max_overlap_elastic(pair.effective_mass, constants.stiffness, velocity)
        return hertz.tangent_stiffness(constants.stiffness, dmax)


LAWS = {"hertz-mindlin": HertzLaw(), "linear": LinearLaw()}
ALIASES = {"hertz": "hertz-mindlin", "hooke": "linear", "linear-spring-dashpot": "linear"}


def get_law(name: str) -> _Law:
    """The law registered under ``name`` (``hertz-mindlin`` or ``linear``; aliases hertz, hooke)."""
    key = ALIASES.get(name, name) if isinstance(name, str) else name
    check_choice("law", key if key in LAWS else name, LAWS)
    return LAWS[key]


def law_takes_stiffness(name) -> bool:
    """Whether ``name`` is a registered law that takes a stiffness (an explicit K, a stiffness rule or a
    characteristic velocity: :attr:`_Law.takes_stiffness`); False for a name that is not a law (a
    script's model demdt does not reproduce, or none)."""
    key = ALIASES.get(name, name) if isinstance(name, str) else None
    return key in LAWS and LAWS[key].takes_stiffness


def _linear_dimensionless(z: float, no_tension: bool):
    """Linear y'' = -y - 2 zeta y', y(0)=0, y'(0)=1 in closed form: (e, tau, y_max, f_max, y_end).

    tau ends the force (at y = 0, or where the force reaches 0 with no tension, then y_end > 0)."""
    if z >= 1.0 and not no_tension:
        raise DemdtInputError("damping_ratio", z, "must be < 1: an overdamped linear contact never separates")
    if z >= 1.0:  # overdamped, only reachable with no_tension
        from scipy.integrate import solve_ivp  # pragma: no cover - rare branch, checked by ODE tests

        def rhs(_t, s):
            return (s[1], -max(s[0] + 2 * z * s[1], 0.0))

        def end(_t, s):
            return s[0] + 2 * z * s[1]

        end.terminal, end.direction = True, -1
        sol = solve_ivp(rhs, (0, 100), (0.0, 1.0), method="DOP853", rtol=1e-12, atol=1e-15, events=end)
        return (linear.restitution_no_tension(z), float(sol.t_events[0][0]), float(sol.y[0].max()), 2 * z,
                float(sol.y_events[0][0][0]))
    w = math.sqrt(1.0 - z * z)
    t_max = math.atan2(w, z) / w
    y_max = math.exp(-z * t_max) * math.sin(w * t_max) / w
    a, b = (1.0 - 2.0 * z * z) / w, 2.0 * z

    def f(s):
        return math.exp(-z * s) * (a * math.sin(w * s) + b * math.cos(w * s))

    s_star = math.atan2(w * a - z * b, z * a + w * b) / w
    if s_star < 0:
        s_star += math.pi / w
    f_max = max(f(0.0), f(s_star))
    if no_tension:
        e = linear.restitution_no_tension(z)
        tau = -math.log(e) / z if z > 0 else math.pi / w
    else:
        e = linear.restitution_with_tension(z)
        tau = math.pi / w
    y_end = max(math.exp(-z * tau) * math.sin(w * tau) / w, 0.0)  # overlap where the contact ends
    return e, tau, y_max, f_max, y_end


__all__ = ["ContactConstants", "ContinuousCollision", "DAMPING_RULES", "LAWS", "get_law", "law_takes_stiffness",
           "damping_ratio_from_restitution", "hertz", "linear"]
