"""The time-step ladder of ``demdt verify``: which steps are run, what each costs, and how they compare.

The ladder of a case (:func:`build_ladder`) is built from :func:`demdt.recommend` called on the case's
:class:`~demdt.model.contactset.ContactSet` and speed range (the same call as ``demdt recommend``), and from
the rules of thumb that call evaluates (:mod:`demdt.advisor.rules`, its ``rules`` rows):

============  =================================================================
``demdt``     demdt's recommendation
``2x``        twice it
``0.5x``      half of it
``rayleigh``  EDEM's 20 % of the Rayleigh time (rules.EDEM_RAYLEIGH_FRACTION)
``t_c/50``    t_c / 50 (rules.MERCURY_FRACTION), the reference
============  =================================================================

``quick`` (the CI run) runs ``demdt``, ``2x`` and ``0.5x`` only, and ``0.5x`` is the reference: the rules'
steps are listed but not run.

Cost: before anything runs, the steps of each run (simulated time / dt) times the particle count is
checked against :data:`MAX_PARTICLE_STEPS` (and the steps alone against :data:`MAX_STEPS`), so a ladder
that would take days is refused in one line.

Comparison (:func:`compare`): for an observable that is a time series, the block average over the steady
window and its Flyvbjerg-Petersen standard error (:func:`demdt.verify.stats.block_average`); for a scalar,
its value (and the case's standard error where it gives one). Each rung's difference to the reference is
given in units of the combined standard error sqrt(s^2 + s_ref^2) (:func:`demdt.verify.stats.difference_in_sigma`);
beyond :data:`SIGNIFICANCE` it differs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..advisor import recommend
from ..advisor.rules import EDEM_RAYLEIGH_FRACTION, MERCURY_FRACTION
from ..errors import DemdtInputError
from ..model.options import DEFAULT_TARGET_ERROR
from .case import CaseRun
from .stats import DEFAULT_STARTUP_FRACTION, BlockStats, block_average, difference_in_sigma

RAYLEIGH_RULE = "EDEM 20 % Rayleigh"
TC50_RULE = "t_c/50 (MercuryDPM, MFiX)"
"""The names of the two rules in :attr:`demdt.advisor.Recommendation.rules` (demdt.advisor.search._rules)."""

RUNG_ROLES = {
    "demdt": "demdt's recommendation",
    "2x": "twice demdt's recommendation",
    "0.5x": "half demdt's recommendation",
    "rayleigh": f"EDEM's {EDEM_RAYLEIGH_FRACTION:.0%} of the Rayleigh time",
    "t_c/50": f"t_c/{1 / MERCURY_FRACTION:.0f} (MercuryDPM, MFiX): the full ladder's reference",
}
"""The rungs of a ladder, in order, with what each step is."""

SIGNIFICANCE = 3.0
"""A difference to the reference beyond this many combined standard errors is significant."""
MAX_PARTICLE_STEPS = 1e11
"""Largest total of (steps x particles) over the ladder's runs: about a day on one core at the ~1e6
particle-steps per second LIGGGHTS 3.8 makes in the drum (docs/benchmarks.md)."""
MAX_STEPS = 2e9
"""Largest total number of steps over the ladder's runs (when the particle count is not known before)."""
MIN_STEPS = 1000
"""Fewest steps of the run at the ladder's largest step: a steady window of samples needs them (the drum
samples every simulated time / 400)."""


@dataclass(frozen=True)
class Rung:
    """One step of the ladder: ``role`` (a key of :data:`RUNG_ROLES`), ``time_step`` (s), ``runs`` (whether
    it is simulated), ``reference`` (the one the others are compared with) and the step in units of
    demdt's recommendation."""

    role: str
    time_step: float
    runs: bool
    reference: bool
    fraction_of_recommended: float

    @property
    def label(self) -> str:
        return self.role + (" (reference)" if self.reference else "")


@dataclass(frozen=True)
class Ladder:
    """The rungs (in :data:`RUNG_ROLES` order), the recommendation they come from and the simulated time (s)."""

    rungs: tuple[Rung, ...]
    recommendation: object          # demdt.advisor.Recommendation
    simulated_time: float
    quick: bool

    @property
    def reference(self) -> Rung:
        return next(r for r in self.rungs if r.reference)

    def steps(self, rung: Rung) -> int:
        """The number of steps of ``rung``'s run."""
        return max(1, round(self.simulated_time / rung.time_step))


def build_ladder(case, *, quick: bool = False, simulated_time: float | None = None,
                 target_error: float = DEFAULT_TARGET_ERROR) -> Ladder:
    """The ladder of ``case`` (see the module doc). ``simulated_time`` (s) defaults to the case's
    ``default_time(quick)``; ``target_error`` (a fraction) is recommend's. Raises DemdtInputError when
    demdt finds no safe step for the case's contacts."""
    options = case.law_options() if hasattr(case, "law_options") else {}
    rec = recommend(case.contacts(), velocity=case.speed_range(), target_error=target_error, **options)
    if rec.status != "ok":
        raise DemdtInputError("case", case.name, f"demdt recommend finds no safe step for its contacts: {rec.message}")
    t = case.default_time(quick) if simulated_time is None else simulated_time
    rules = {r.name: r.dt_s for r in rec.rules}
    dt = rec.dt_s
    steps = {"demdt": dt, "2x": 2.0 * dt, "0.5x": 0.5 * dt, "rayleigh": rules[RAYLEIGH_RULE],
             "t_c/50": rules[TC50_RULE]}
    ref = "0.5x" if quick else "t_c/50"
    rungs = tuple(Rung(role, steps[role], runs=not quick or role in ("demdt", "2x", "0.5x"), reference=role == ref,
                       fraction_of_recommended=steps[role] / dt) for role in RUNG_ROLES)
    largest = max(r.time_step for r in rungs if r.runs)
    if t < MIN_STEPS * largest:
        raise DemdtInputError("--time", f"{t:g} s", f"too short: the run at the largest step ({largest:.4g} s) needs "
                                                    f"at least {MIN_STEPS} steps, {MIN_STEPS * largest:.3g} s")
    return Ladder(rungs, rec, float(t), quick)


def check_cost(ladder: Ladder, n_particles: int | None) -> float:
    """The ladder's total particle-steps (steps when ``n_particles`` is None); DemdtInputError above the cap."""
    steps = sum(ladder.steps(r) for r in ladder.rungs if r.runs)
    if n_particles is None:
        if steps > MAX_STEPS:
            raise DemdtInputError("--time", f"{ladder.simulated_time:g} s",
                                  f"the ladder would take {steps:.3g} steps (above the cap {MAX_STEPS:.0e}): "
                                  "give a shorter simulated time")
        return float(steps)
    cost = float(steps) * n_particles
    if cost > MAX_PARTICLE_STEPS:
        hours = cost / 1e6 / 3600
        raise DemdtInputError("--time", f"{ladder.simulated_time:g} s",
                              f"the ladder would take {steps:.3g} steps x {n_particles} particles = {cost:.3g} "
                              f"particle-steps (about {hours:.0f} h on one core; the cap is "
                              f"{MAX_PARTICLE_STEPS:.0e}): give a shorter simulated time")
    return cost


# ----------------------------------------------------------------------------- comparison
@dataclass(frozen=True)
class Observed:
    """One observable of one run: its mean (the steady-window block average, or the scalar's value) and
    standard error (NaN when unknown); ``plateau`` whether the blocking estimate reached one (a False
    error bar is a lower bound); ``z`` the difference to the reference in combined standard errors and
    ``relative_difference`` (mean / reference - 1); both NaN for the reference itself or when unknown."""

    name: str
    mean: float
    stderr: float
    plateau: bool
    z: float
    relative_difference: float

    @property
    def significant(self) -> bool:
        return abs(self.z) > SIGNIFICANCE


def observe(run: CaseRun, name: str, startup_fraction: float = DEFAULT_STARTUP_FRACTION) -> BlockStats | tuple:
    """The statistic of observable ``name`` in ``run``: a BlockStats for a series, (value, stderr, plateau) for a
    scalar (``plateau`` from ``run.scalar_plateau``, True where absent)."""
    if name in run.series:
        return block_average(run.series[name], run.time, startup_fraction=startup_fraction)
    return float(run.scalars[name]), float(run.scalar_stderr.get(name, math.nan)), bool(run.scalar_plateau.get(name, True))


def compare(runs: dict, ladder: Ladder, observables, startup_fraction: float = DEFAULT_STARTUP_FRACTION) -> dict:
    """{role: tuple of :class:`Observed`} for every rung whose run is ``ok`` (``runs``: role -> CaseRun)."""
    stats = {role: {n: observe(run, n, startup_fraction) for n in observables}
             for role, run in runs.items() if run is not None and run.ok}
    ref = stats.get(ladder.reference.role)
    out = {}
    for role, per in stats.items():
        rows = []
        for name, s in per.items():
            mean, err, plateau = (s.mean, s.stderr, s.plateau) if isinstance(s, BlockStats) else s
            z = rel = math.nan
            if ref is not None and role != ladder.reference.role:
                r = ref[name]
                r_mean = r.mean if isinstance(r, BlockStats) else r[0]
                if isinstance(s, BlockStats):
                    z = difference_in_sigma(s, r)
                elif math.isfinite(err) and math.isfinite(r[1]) and math.hypot(err, r[1]) > 0:
                    z = (mean - r_mean) / math.hypot(err, r[1])
                rel = mean / r_mean - 1.0 if r_mean != 0 else math.nan
            rows.append(Observed(name, float(mean), float(err), bool(plateau), float(z), float(rel)))
        out[role] = tuple(rows)
    return out
