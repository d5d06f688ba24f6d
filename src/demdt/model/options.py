"""The run options of a time-step question, validated once, and the shared parsers of their values.

:class:`RunOptions` holds everything besides the contact pairs that ``recommend`` (and, for the
law and integrator, ``collide``) needs: the contact law and its stiffness, the integrator, the
tension and damping choices, the error target, the speed range, the contact phase, the metric and
the grid sizes. Every front end builds one: the CLI from its flags (:mod:`demdt.cli.args`), a TOML
setup from its ``[run]`` table (:mod:`demdt.model.config`), ``check`` from its flags; the engines
read the same object. Each field may be given as a value in SI or as text with units; the
parsers below turn it into SI once, in ``__post_init__``, and every error is a
:class:`demdt.errors.DemdtInputError` naming the field (front ends rename it to their flag or key).

The parsers are shared by every front end, so a value reads the same everywhere:

* :func:`parse_target` -- ``"5%"`` or ``0.05``, a fraction in (0, 1); a bare ``5`` is refused;
* :func:`parse_speeds` -- ``"0.5..10"``, ``"1.8..36 km/h"``, ``"3"`` or ``(0.5, 10)``: (lo, hi) m/s, > 0;
* :func:`parse_phase` -- ``worst``, ``mean`` or a fixed phase in [0, 1);
* :func:`parse_count` -- a whole number in [low, high]: ``2.5`` is an error, never 2;
* :func:`parse_switch` -- a boolean;
* :func:`parse_metrics` -- one metric or a list (``"restitution,spin"``, ``["spin"]``): canonical names;
* :func:`parse_angle`, :func:`parse_angle_range` -- impact angles in degrees in [0, 90): ``"30deg"``,
  ``"0.5rad"``, ``"0..80deg"`` (a bare number is degrees);
* :func:`parse_spin` -- a spin about +z in rad/s: ``"100rad/s"``, ``"600rpm"``, ``-50`` (bare: rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from numbers import Integral, Real
from typing import Any, Mapping

import numpy as np

from ..errors import DemdtInputError
from ..laws import get_law
from .vocab import DAMPING_RULES, INTEGRATORS, LAWS, METRICS, PHASE_MODES, STIFFNESS_RULES, did_you_mean, normalize

__all__ = ["RunOptions", "parse_target", "parse_speeds", "parse_phase", "parse_count", "parse_switch",
           "parse_metrics", "parse_angle", "parse_angle_range", "parse_spin", "LAW_FIELDS", "LINEAR_ONLY_FIELDS",
           "MAX_SPEEDS", "MAX_PHASES", "MAX_ANGLES", "DEFAULT_ANGLE_RANGE", "DEFAULT_ANGLES", "DEFAULT_METRICS"]

MAX_SPEEDS = 200
"""Largest number of speeds over the range (geometric grid)."""
MAX_PHASES = 1000
"""Largest number of contact phases k/N."""
DEFAULT_SPEED_RANGE = (0.5, 10.0)
"""m/s: the paper's range (Ghasemi, Mousavi & Banisi), gentle flow in chutes and hoppers (~0.5-2 m/s)
up to the cascading and cataracting impacts of tumbling mills (~10 m/s); every command's default."""
DEFAULT_TARGET_ERROR = 0.05
"""The admissible error every command defaults to: 5 %, the paper's alpha."""
DEFAULT_METRICS = "restitution"
"""The metric(s) ``recommend`` holds the step to by default: the normal restitution alone (README,
'Metrics and impact angles', gives the evidence); every other metric's error is reported beside it."""
DEFAULT_ANGLE_RANGE = (0.0, 80.0)
"""Degrees: the impact angles (from the normal) ``recommend`` takes the worst case over: head-on up
to 80 degrees, where every friction mu <= 0.8 slides throughout (Psi1 = 2 tan(theta)/(mu (1 + e)) >= 7)
and the spin error has fallen off (docs/physics.md, 'Metrics')."""
DEFAULT_ANGLES = 9
"""Impact angles over the range, evenly spaced (0, 10, ..., 80 degrees by default)."""
MAX_ANGLES = 90
"""Largest number of impact angles."""
ANGLE_UNITS = ("deg", "degree", "degrees", "rad", "radian", "radians")
SPIN_UNITS = ("rad/s", "rpm", "1/s")

LAW_FIELDS = ("law", "stiffness", "stiffness_rule", "characteristic_velocity", "integrator", "no_tension", "damping")
"""The options that are :func:`demdt.collide` keywords (the contact law and the integrator)."""
LINEAR_ONLY_FIELDS = ("stiffness", "stiffness_rule", "characteristic_velocity")
"""Options of a law that takes a stiffness (``get_law(name).takes_stiffness``: the linear law only);
Hertz-Mindlin takes its stiffness from E* and R*."""

# -- shared parsers ------------------------------------------------------------------------------
def parse_target(value: Any, name: str) -> float:
    """An admissible error as a fraction in (0, 1): ``"5%"``, ``"0.5 %"`` or ``0.05``."""
    from ..units import parse_quantity

    x = parse_quantity(value, "%", name=name)
    if not 0.0 < x < 1.0:
        raise DemdtInputError(name, value, 'must lie in (0%, 100%), e.g. "5%" or 0.05')
    return x


def parse_speeds(value: Any, name: str) -> tuple[float, float]:
    """A speed range ``lo..hi`` or one speed (m/s, units allowed) as (lo, hi) with 0 < lo <= hi."""
    from ..units import parse_range

    lo, hi = parse_range(value, "m/s", name=name)
    if not lo > 0.0:
        raise DemdtInputError(name, value, "speeds must be > 0 m/s, e.g. 0.5..10 or 2 m/s")
    return lo, hi


def parse_phase(value: Any, name: str) -> str | float:
    """``worst``, ``mean`` (see :data:`demdt.model.vocab.PHASE_MODES`) or a fixed contact phase in [0, 1)."""
    from ..units import parse_quantity, starts_with_number

    allowed = "expected worst, mean or a fixed contact phase in [0, 1)"
    if isinstance(value, str) and not starts_with_number(value):
        key = normalize(value)
        if key in PHASE_MODES:
            return key
        raise DemdtInputError(name, value, allowed + did_you_mean(value, list(PHASE_MODES)))
    if isinstance(value, (bool, np.bool_)):
        raise DemdtInputError(name, value, allowed)
    try:
        x = parse_quantity(value, "1", name=name)
    except DemdtInputError:
        raise DemdtInputError(name, value, allowed) from None
    if not 0.0 <= x < 1.0:
        raise DemdtInputError(name, value, "a fixed contact phase must lie in [0, 1)")
    return x


def parse_count(value: Any, name: str, low: int, high: int) -> int:
    """A whole number in [low, high]: ``3``, ``"3"`` (or a real with a whole value, ``3.0``).

    ``2.5`` and ``"2.5"`` are errors, never truncated to 2; booleans are refused.
    """
    allowed = f"expected an integer in [{low}, {high}]"
    if isinstance(value, (bool, np.bool_)):
        raise DemdtInputError(name, value, allowed)
    if isinstance(value, Integral):
        n = int(value)
    elif isinstance(value, str):
        try:
            n = int(value.strip())
        except ValueError:
            raise DemdtInputError(name, value, allowed) from None
    elif isinstance(value, Real) and float(value).is_integer():
        n = int(value)
    else:
        raise DemdtInputError(name, value, allowed)
    if not low <= n <= high:
        raise DemdtInputError(name, value, allowed)
    return n


def parse_switch(value: Any, name: str) -> bool:
    """A boolean (true or false); a string such as ``"yes"`` is refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise DemdtInputError(name, value, "expected true or false")
    return bool(value)


def parse_metrics(value: Any, name: str) -> str:
    """One metric or several (a comma-separated string or a list) as canonical names joined by ','
    (in the given order, duplicates dropped); each resolved by :data:`~demdt.model.vocab.METRICS`."""
    items = value.split(",") if isinstance(value, str) else value
    if isinstance(items, (list, tuple)) and items and all(isinstance(i, str) for i in items):
        names = [METRICS.resolve(i, name) for i in items]
        return ",".join(dict.fromkeys(names))
    raise DemdtInputError(name, value, "expected a metric or a list of them; " + METRICS.allowed(value))


def _with_unit_of(value: Any, units: tuple, name: str, example: str) -> None:
    """Refuse a unit outside ``units`` before pint converts it (``30%`` as 0.3 rad, ``1Hz`` as 1 rad/s)."""
    from ..units import starts_with_number

    if isinstance(value, str) and starts_with_number(value):
        import re

        unit = re.sub(r"^[\s+-]*(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?", "", value.strip()).strip()
        if unit and unit not in units:
            raise DemdtInputError(name, value, f"the unit must be one of {', '.join(units)}, e.g. {example}")


def parse_angle(value: Any, name: str) -> float:
    """An impact angle from the normal in degrees, in [0, 90): ``30``, ``"30deg"``, ``"0.5rad"``."""
    from ..units import parse_quantity

    if isinstance(value, (bool, np.bool_)):
        raise DemdtInputError(name, value, "expected an angle in [0, 90) degrees, e.g. 30deg")
    _with_unit_of(value, ANGLE_UNITS, name, "30deg or 0.5rad")
    x = parse_quantity(value, "deg", name=name)
    if not 0.0 <= x < 90.0:
        raise DemdtInputError(name, value, "an impact angle must lie in [0, 90) degrees from the normal "
                                           "(90 is a graze without impact), e.g. 30deg")
    return x


def parse_angle_range(value: Any, name: str) -> tuple[float, float]:
    """A range of impact angles ``lo..hi`` (degrees, each in [0, 90)) or one angle, as (lo, hi)."""
    if isinstance(value, (list, tuple)) and len(value) == 2:
        lo, hi = (parse_angle(v, name) for v in value)
    elif isinstance(value, str) and ".." in value:
        parts = value.split("..")
        if len(parts) != 2 or not parts[0].strip() or not parts[1].strip():
            raise DemdtInputError(name, value, "a range is written lo..hi, e.g. 0..80deg")
        unit_last = parts[1].strip().lstrip("0123456789.eE+- ")
        lo = parse_angle(parts[0].strip() + (unit_last if parts[0].strip().replace(".", "").isdigit() else ""), name)
        hi = parse_angle(parts[1], name)
    else:
        lo = hi = parse_angle(value, name)
    if lo > hi:
        raise DemdtInputError(name, value, f"the range is reversed ({lo:g} > {hi:g} degrees); write lo..hi")
    return lo, hi


def parse_spin(value: Any, name: str) -> float:
    """A spin about +z in rad/s (either sign): ``100``, ``"100rad/s"``, ``"600rpm"``."""
    from ..units import parse_quantity

    if isinstance(value, (bool, np.bool_)):
        raise DemdtInputError(name, value, "expected a spin such as 100rad/s or 600rpm")
    _with_unit_of(value, SPIN_UNITS, name, "100rad/s or 600rpm")
    return parse_quantity(value, "rad/s", name=name)


def _positive(value: Any, unit: str, name: str, example: str) -> float:
    from ..units import parse_quantity

    x = parse_quantity(value, unit, name=name)
    if not x > 0.0:
        raise DemdtInputError(name, value, f"must be > 0 {unit}, e.g. {example}")
    return x


# -- the options object --------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOptions:
    """The run options (SI), validated and canonicalised on construction.

    law: a name of :data:`~demdt.model.vocab.LAWS` (aliases accepted, stored canonical).
    stiffness: explicit linear stiffness K (N/m) or None; replaces the stiffness rule.
    stiffness_rule: :data:`~demdt.model.vocab.STIFFNESS_RULES`, linear law only.
    characteristic_velocity: m/s for the ``liggghts`` rule, or None (``recommend``: the top of the
        speed range; ``collide``: each case's own speed).
    integrator: :data:`~demdt.model.vocab.INTEGRATORS`. no_tension: clamp the force at >= 0.
    damping: :data:`~demdt.model.vocab.DAMPING_RULES`.
    target_error: admissible error, a fraction in (0, 1). velocity: (lo, hi) approach speeds, m/s.
    phase: ``worst``, ``mean`` or a fixed phase in [0, 1). metric: one or more names of
    :data:`~demdt.model.vocab.METRICS`, stored canonical and joined by ',' (the step keeps every one
    below the target). speeds, phases: grid sizes over the speed range ([1, MAX_SPEEDS]) and the
    phase ([1, MAX_PHASES]). impact_angle: (lo, hi) degrees from the normal in [0, 90), the speeds
    being the impact speed |V| (V_n = |V| cos theta); angles: their count ([1, MAX_ANGLES], evenly
    spaced; 1 if lo = hi). spin_a, spin_b: initial spins about +z, rad/s (frame of docs/oblique.md).
    packing_depth (m) or static_overlap (m), coordination: the packing cap of :mod:`demdt.advisor.packing`.

    The linear-only options with another law, and a characteristic velocity with a rule that does
    not use it, are errors.
    """

    law: str = "hertz-mindlin"
    stiffness: float | None = None
    stiffness_rule: str = "liggghts"
    characteristic_velocity: float | None = None
    integrator: str = "velocity-verlet"
    no_tension: bool = False
    damping: str = "formula"
    target_error: float = DEFAULT_TARGET_ERROR
    velocity: tuple[float, float] = DEFAULT_SPEED_RANGE
    phase: str | float = "worst"
    metric: str = DEFAULT_METRICS
    speeds: int = 5
    phases: int = 24
    impact_angle: tuple[float, float] = DEFAULT_ANGLE_RANGE
    angles: int = DEFAULT_ANGLES
    spin_a: float = 0.0
    spin_b: float = 0.0
    # the packing cap (issue 10; demdt.advisor.packing): a bed depth (m) or static overlap (m), coordination
    packing_depth: float | None = None
    static_overlap: float | None = None
    coordination: float | None = None

    def __post_init__(self):
        raw = {f.name: getattr(self, f.name) for f in fields(self)}  # errors quote what the user gave

        def put(name, value):
            object.__setattr__(self, name, value)

        put("law", LAWS.resolve(self.law, "law"))
        if self.stiffness is not None:
            put("stiffness", _positive(self.stiffness, "N/m", "stiffness", "2e7 N/m"))
        put("stiffness_rule", STIFFNESS_RULES.resolve(self.stiffness_rule, "stiffness_rule"))
        if self.characteristic_velocity is not None:
            put("characteristic_velocity", _positive(self.characteristic_velocity, "m/s", "characteristic_velocity",
                                                     "2 m/s"))
        put("integrator", INTEGRATORS.resolve(self.integrator, "integrator"))
        put("no_tension", parse_switch(self.no_tension, "no_tension"))
        put("damping", DAMPING_RULES.resolve(self.damping, "damping"))
        put("target_error", parse_target(self.target_error, "target_error"))
        put("velocity", parse_speeds(self.velocity, "velocity"))
        put("phase", parse_phase(self.phase, "phase"))
        put("metric", parse_metrics(self.metric, "metric"))
        put("speeds", parse_count(self.speeds, "speeds", 1, MAX_SPEEDS))
        put("phases", parse_count(self.phases, "phases", 1, MAX_PHASES))
        put("impact_angle", parse_angle_range(self.impact_angle, "impact_angle"))
        put("angles", parse_count(self.angles, "angles", 1, MAX_ANGLES))
        put("spin_a", parse_spin(self.spin_a, "spin_a"))
        put("spin_b", parse_spin(self.spin_b, "spin_b"))
        if (self.packing_depth, self.static_overlap, self.coordination) != (None, None, None):
            from ..advisor.packing import PackingLoad  # the packing cap's fields, validated and in SI
            load = PackingLoad.from_values(self.packing_depth, self.static_overlap, self.coordination)
            for name in ("packing_depth", "static_overlap", "coordination"):
                put(name, getattr(load, name))
        if not get_law(self.law).takes_stiffness:
            if self.stiffness is not None:
                raise DemdtInputError("stiffness", raw["stiffness"], _linear_only(self.law))
            if self.stiffness_rule != "liggghts":
                raise DemdtInputError("stiffness_rule", raw["stiffness_rule"], _linear_only(self.law))
            if self.characteristic_velocity is not None:
                raise DemdtInputError("characteristic_velocity", raw["characteristic_velocity"], _linear_only(self.law))
        elif self.characteristic_velocity is not None and self.stiffness_basis != "liggghts":
            raise DemdtInputError("characteristic_velocity", raw["characteristic_velocity"],
                                  f"only used by the liggghts stiffness rule; the stiffness here is "
                                  f"{self.stiffness_basis}")

    @property
    def stiffness_basis(self) -> str:
        """Where the stiffness comes from: ``hertz`` (E*, R*), ``explicit`` (a K) or the linear rule."""
        if not get_law(self.law).takes_stiffness:
            return "hertz"
        return "explicit" if self.stiffness is not None else self.stiffness_rule

    def updated(self, given: Mapping[str, Any]) -> "RunOptions":
        """These options with the ones a user gave (field name -> value, SI or text) replaced.

        This is how a front end lays what a user typed over a base (the defaults, or a setup file's
        ``[run]`` under command-line flags). An explicit ``stiffness`` replaces the stiffness rule
        and a ``stiffness_rule`` an explicit stiffness; the base's options that the given ones make
        inapplicable are dropped (another law drops the linear-only ones; an explicit K or the
        ``rayleigh`` rule drops the characteristic velocity). Giving both ``stiffness`` and
        ``stiffness_rule``, or a linear-only option (even with its default value) for another law,
        is an error naming the field.
        """
        names = {f.name for f in fields(self)}
        for key, value in given.items():
            if key not in names:
                raise DemdtInputError(key, value, "not a run option; valid names are " + ", ".join(sorted(names)))
        values = dict(given)
        if "stiffness" in given and "stiffness_rule" in given:
            raise DemdtInputError("stiffness_rule", given["stiffness_rule"],
                                  "give an explicit stiffness or a stiffness rule, not both")
        if "stiffness" in given:
            values["stiffness_rule"] = "liggghts"
        if "stiffness_rule" in given:
            values["stiffness"] = None
        if "law" in given and not get_law(LAWS.resolve(given["law"], "law")).takes_stiffness:
            for key in LINEAR_ONLY_FIELDS:
                values.setdefault(key, _DEFAULTS[key])
        if "characteristic_velocity" not in given and (
                "stiffness" in given or STIFFNESS_RULES.resolve(given.get("stiffness_rule", "liggghts")) != "liggghts"):
            values["characteristic_velocity"] = None
        new = replace(self, **values)
        if not get_law(new.law).takes_stiffness:
            for key in LINEAR_ONLY_FIELDS:
                if key in given:
                    raise DemdtInputError(key, given[key], _linear_only(new.law))
        return new

    def collide_kwargs(self) -> dict:
        """The contact law and integrator as :func:`demdt.collide` keyword arguments."""
        return {name: getattr(self, name) for name in LAW_FIELDS}

    def recommend_kwargs(self) -> dict:
        """Every option as :func:`demdt.advisor.recommend` keyword arguments."""
        return {**self.collide_kwargs(), "velocity": self.velocity, "target_error": self.target_error,
                "phase": self.phase, "metric": self.metric, "speeds": self.speeds, "phases": self.phases,
                "impact_angle": self.impact_angle, "angles": self.angles, "spin_a": self.spin_a,
                "spin_b": self.spin_b,
                "packing_depth": self.packing_depth, "static_overlap": self.static_overlap,
                "coordination": self.coordination}


def _linear_only(law: str) -> str:
    return f"applies to the linear law only; the law is {law!r} (Hertz-Mindlin takes its stiffness from E* and R*)"


_DEFAULTS = {f.name: f.default for f in fields(RunOptions)}
