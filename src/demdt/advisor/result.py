"""The typed result of :func:`demdt.recommend` (SI units, errors in percent).

A :class:`Recommendation` holds the step, its :class:`Binding` (the pair, by its index in the pairs
given, with the speed, phase and metric that set the step), the :class:`Limit` records that can bind
(the collision error of the requested metric and the integrator's stability limit), the
:class:`~demdt.model.validity.Validity` of the collisions, one :class:`PairResult` per pair and
one :class:`RuleResult` per rule of thumb. ``to_dict()`` is the JSON form documented in the README
('JSON output'); the text form is ``demdt.cli.format.format_recommendation``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .. import exitcodes
from ..jsonout import json_safe
from ..model.validity import Validity

LIMIT_KINDS = ("collision-error", "stability", "packing-stability")
RECOMMENDATION_STATUSES = ("ok", "unreachable")


@dataclass(frozen=True)
class Binding:
    """What sets the recommended step.

    pair_index : index of the binding pair in the pairs given to :func:`recommend` (for a
        :class:`~demdt.model.contactset.ContactSet`: in its ``contacts``).
    pair : that pair's label. velocity_m_s, phase, impact_angle_deg : the impact speed |V|, contact
    phase and impact angle (degrees from the normal) where it binds.
    metric : the metric of the requested set that binds (its error is the largest at the step),
        ``stability`` when the integrator's stability limit caps the step (``packing-stability``: a
        packed bed's limit, ``recommend --packing``).
    """

    pair_index: int
    pair: str
    velocity_m_s: float
    phase: float
    metric: str
    impact_angle_deg: float = 0.0


@dataclass(frozen=True)
class Limit:
    """One limit that can bind the step.

    kind : ``collision-error`` (the largest step keeping the error of ``metric`` below the target,
        smallest over the pairs) or ``stability`` (the integrator's limit for the stiffest contact of
        the set, smallest over the pairs) or ``packing-stability`` (a packed bed's limit, with
        ``recommend --packing``: :mod:`demdt.advisor.packing`).
    dt_s : the step this limit allows (NaN: no step satisfies it). pair_index, pair : the pair that
        sets it. binds : whether it is the limit that sets the recommended step.
    """

    kind: str
    metric: str
    dt_s: float
    pair_index: int
    pair: str
    binds: bool
    note: str = ""


@dataclass(frozen=True)
class RuleResult:
    """A rule of thumb evaluated on the same case: its dt (s), the simulated worst error (%) of the
    metric set, and ``metric_errors_percent``: every metric's worst error at its dt (None: not
    applicable to any case)."""

    name: str
    dt_s: float
    predicted_error_percent: float
    ratio_to_recommended: float
    note: str = ""
    metric_errors_percent: dict = field(default_factory=dict)


@dataclass(frozen=True)
class MetricReport:
    """One metric's worst error (%) at the recommended step, over the pairs, speeds, impact angles
    and (dense) phases. error_percent None: not applicable to any case (``note`` says why).
    in_metric_set : whether the step is held to it; within_target : in the set and below the target.
    velocity_m_s, impact_angle_deg, phase, pair_index, pair : where it is worst."""

    metric: str
    error_percent: float | None
    in_metric_set: bool
    within_target: bool
    velocity_m_s: float
    impact_angle_deg: float
    phase: float
    pair_index: int
    pair: str
    note: str = ""


@dataclass(frozen=True)
class PairResult:
    """The safe step of one pair and where it binds.

    index : the pair's position in the pairs given. pair : its label. dt_s : its own largest safe
    step for the collision error (NaN if unreachable), at velocity_m_s and phase with
    predicted_error_percent. stability_limit_s : the integrator's limit for this pair.
    max_overlap_ratio : the dt -> 0 maximum overlap at the top speed / the smaller radius.
    """

    pair: str
    dt_s: float
    velocity_m_s: float
    phase: float
    predicted_error_percent: float
    rayleigh_time_s: float
    contact_time_s: float
    hertz_time_s: float
    status: str
    index: int
    stability_limit_s: float
    max_overlap_ratio: float
    impact_angle_deg: float = 0.0


@dataclass(frozen=True)
class Recommendation:
    """Result of :func:`recommend` (SI units).

    status : ``ok`` (``dt_s`` is the recommended step) or ``unreachable`` (no step meets the target;
        ``dt_s`` is NaN and ``message`` says why). validity : how far the collisions are from the
        small-strain contact the laws assume (:mod:`demdt.model.validity`); an ``ok`` step whose
        validity is ``unreliable`` is not a reliable answer.
    The times (Rayleigh, contact, Hertz, eq 17) are the binding pair's at the binding case's normal
    speed V_n = |V| cos theta. metric : the metric set, names joined by ','; metrics : the same as a
    tuple. impact_angle_range_deg, impact_angles_deg : the angle axis; spins_rad_s : (spin_a, spin_b).
    metric_errors : every metric's worst error at the step (:class:`MetricReport`; empty without a step).
    evaluated_steps : the steps given to ``recommend(evaluate_steps=...)``, each as a :class:`RuleResult`.
    """

    dt_s: float
    status: str
    message: str
    predicted_error_percent: float
    target_error_percent: float
    metric: str
    binding: Binding
    limits: tuple[Limit, ...]
    validity: Validity
    fraction_of_rayleigh: float
    fraction_of_contact_time: float
    fraction_of_hertz_time: float
    fraction_of_paper_eq17_time: float
    rayleigh_time_s: float
    contact_time_s: float
    hertz_time_s: float
    stability_limit_s: float
    steps_per_simulated_second: float
    method: str
    law: str
    integrator: str
    no_tension: bool
    damping: str
    phase: str
    velocity_range_m_s: tuple
    pairs: list[PairResult] = field(default_factory=list)
    rules: list[RuleResult] = field(default_factory=list)
    metrics: tuple = ("restitution",)
    impact_angle_range_deg: tuple = (0.0, 0.0)
    impact_angles_deg: tuple = (0.0,)
    spins_rad_s: tuple = (0.0, 0.0)
    metric_errors: list[MetricReport] = field(default_factory=list)
    evaluated_steps: list[RuleResult] = field(default_factory=list)

    # the binding fields under their flat names (the Python API of the README)
    @property
    def binding_pair(self) -> str:
        return self.binding.pair

    @property
    def binding_metric(self) -> str:
        return self.binding.metric

    @property
    def binding_velocity_m_s(self) -> float:
        return self.binding.velocity_m_s

    @property
    def binding_phase(self) -> float:
        return self.binding.phase

    @property
    def binding_impact_angle_deg(self) -> float:
        return self.binding.impact_angle_deg

    def metric_error(self, name: str) -> MetricReport:
        """The :class:`MetricReport` of metric ``name``."""
        return next(r for r in self.metric_errors if r.metric == name)

    @property
    def binding_limit(self) -> Limit:
        """The limit that sets the step."""
        return next(lim for lim in self.limits if lim.binds)

    @property
    def exit_code(self) -> int:
        """``demdt recommend``'s exit code (:mod:`demdt.exitcodes`): 1 without a safe step, else 3
        outside the validity envelope, else 0."""
        return exitcodes.verdict(negative=self.status != "ok", reliable=self.validity.reliable)

    def to_dict(self) -> dict:
        """The stable JSON form (documented in README, 'JSON output'); non-finite numbers -> null."""
        d = asdict(self)
        d["validity"]["reliable"] = self.validity.reliable
        d["exit_code"] = self.exit_code
        return json_safe(d)

