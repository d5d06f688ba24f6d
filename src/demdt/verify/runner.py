"""``demdt verify``'s engine room: run a case at every step of its ladder and judge demdt's step.

:func:`verify` builds the ladder (:func:`demdt.verify.ladder.build_ladder`), refuses one that would take
days (:func:`~demdt.verify.ladder.check_cost`), runs the rungs (``jobs`` at a time, each with ``np`` MPI
processes; the longest first), checks that every run had the same particle count (same initial state),
compares the observables with the reference and returns a :class:`VerifyResult`.

Verdicts (:data:`VERDICTS`) and exit codes (:mod:`demdt.exitcodes`): ``holds`` 0 (demdt's step ran stably
and no observable differs from the reference by more than :data:`~demdt.verify.ladder.SIGNIFICANCE`
combined standard errors); ``differs`` and ``unstable`` 1; ``no-reference`` (the reference run did not end
``ok``) and ``inconsistent`` (the runs' particle counts differ) 3.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field

from .. import exitcodes
from ..errors import DemdtInputError
from ..jsonout import json_safe
from ..model.options import DEFAULT_TARGET_ERROR
from .case import CaseRun
from .ladder import SIGNIFICANCE, Ladder, Observed, Rung, build_ladder, check_cost, compare
from .stats import DEFAULT_STARTUP_FRACTION

VERDICTS = {
    "holds": "demdt's step is stable and every observable agrees with the reference",
    "differs": "an observable at demdt's step differs significantly from the reference",
    "unstable": "the run at demdt's step did not end ok (lost atoms, energy blow-up, failure)",
    "no-reference": "the reference run did not end ok: nothing to compare with",
    "inconsistent": "the runs do not have the same particle count (not the same initial state)",
}
EXIT_CODES = {"holds": exitcodes.OK, "differs": exitcodes.NEGATIVE, "unstable": exitcodes.NEGATIVE,
              "no-reference": exitcodes.UNRELIABLE, "inconsistent": exitcodes.UNRELIABLE}
NOT_RUN = "not-run"
"""The status of a rung the ladder lists but does not run (``--quick``)."""
DEFAULT_TIMEOUT = 3600.0
"""s, per run."""


@dataclass(frozen=True)
class RungResult:
    """One rung: its step and how its run ended (``status`` a CaseRun status or ``not-run``), the particle
    count, wall-clock time (s), the number of steps, each observable (empty unless ``ok``) and the run's
    spectra (:attr:`demdt.verify.case.CaseRun.spectra`, shown, not compared)."""

    rung: Rung
    status: str
    message: str
    n_particles: int
    wall_time_s: float
    steps: int
    observed: tuple[Observed, ...]
    spectra: dict = field(default_factory=dict)

    @property
    def differs(self) -> bool:
        return any(o.significant for o in self.observed)


@dataclass(frozen=True)
class VerifyResult:
    """The verdict on demdt's step for one case (SI units; see the module doc for ``status``)."""

    case: str
    description: str
    observables: dict
    simulated_time_s: float
    quick: bool
    jobs: int
    np: int
    ladder: Ladder
    rungs: tuple[RungResult, ...]
    status: str
    message: str
    wall_time_s: float

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.status]

    @property
    def recommendation(self):
        return self.ladder.recommendation

    def rung(self, role: str) -> RungResult:
        return next(r for r in self.rungs if r.rung.role == role)

    def to_dict(self) -> dict:
        rec = self.recommendation
        return json_safe({
            "case": self.case, "description": self.description, "observables": self.observables,
            "status": self.status, "message": self.message, "exit_code": self.exit_code,
            "simulated_time_s": self.simulated_time_s, "quick": self.quick, "jobs": self.jobs, "np": self.np,
            "wall_time_s": self.wall_time_s, "significance_sigma": SIGNIFICANCE,
            "reference": self.ladder.reference.role,
            "recommendation": {"dt_s": rec.dt_s, "target_error_percent": rec.target_error_percent,
                               "metric": rec.metric, "velocity_range_m_s": list(rec.velocity_range_m_s),
                               "binding_pair": rec.binding.pair, "binding_metric": rec.binding.metric,
                               "contact_time_s": rec.contact_time_s, "rayleigh_time_s": rec.rayleigh_time_s,
                               "rules": [asdict(r) for r in rec.rules]},
            "rungs": [{"role": r.rung.role, "label": r.rung.label, "dt_s": r.rung.time_step,
                       "fraction_of_recommended": r.rung.fraction_of_recommended, "reference": r.rung.reference,
                       "status": r.status, "message": r.message, "n_particles": r.n_particles,
                       "wall_time_s": r.wall_time_s, "steps": r.steps,
                       "observables": {o.name: {"mean": o.mean, "stderr": o.stderr, "plateau": o.plateau,
                                                "z": o.z, "relative_difference": o.relative_difference}
                                       for o in r.observed},
                       "spectra": r.spectra} for r in self.rungs],
        })


def check_observables(case, names) -> tuple[str, ...]:
    """``names`` (None: all of the case's) checked against the case's observables."""
    known = tuple(case.observables)
    if not names:
        return known
    for n in names:
        if n not in case.observables:
            raise DemdtInputError("--observable", n, f"{case.name} has the observables {', '.join(known)}")
    return tuple(dict.fromkeys(names))


def verify(case, *, quick: bool = False, simulated_time: float | None = None, observables=None,
           target_error: float = DEFAULT_TARGET_ERROR, jobs: int = 1, np: int = 1,
           timeout: float = DEFAULT_TIMEOUT, progress=None) -> VerifyResult:
    """Run ``case`` at every step of its ladder and compare (module doc). ``progress(text)`` is called
    after each run. Raises DemdtInputError for bad input before anything runs."""
    names = check_observables(case, observables)
    for name, value in (("--jobs", jobs), ("--np", np)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise DemdtInputError(name, value, "expected a whole number >= 1")
    t0 = time.perf_counter()
    ladder = build_ladder(case, quick=quick, simulated_time=simulated_time, target_error=target_error)
    check_cost(ladder, getattr(case, "n_particles", None))
    todo = sorted((r for r in ladder.rungs if r.runs), key=ladder.steps, reverse=True)

    def one(rung: Rung) -> CaseRun:
        run = case.run(rung.time_step, ladder.simulated_time, np=np, timeout=timeout)
        if progress is not None:
            progress(f"{rung.role:>8}: dt = {rung.time_step:.4g} s, {run.status}, {run.wall_time_s:.1f} s")
        return run

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        runs = dict(zip((r.role for r in todo), pool.map(one, todo)))
    observed = compare(runs, ladder, names, getattr(case, "startup_fraction", DEFAULT_STARTUP_FRACTION))
    rows = []
    for rung in ladder.rungs:
        run = runs.get(rung.role)
        if run is None:
            rows.append(RungResult(rung, NOT_RUN, "listed, not run (--quick)", 0, math.nan, ladder.steps(rung), ()))
        else:
            rows.append(RungResult(rung, run.status, run.message, run.n_particles, run.wall_time_s,
                                   ladder.steps(rung), observed.get(rung.role, ()), run.spectra if run.ok else {}))
    status, message = _verdict(rows, ladder)
    return VerifyResult(case=case.name, description=case.description,
                        observables={n: case.observables[n] for n in names}, simulated_time_s=ladder.simulated_time,
                        quick=quick, jobs=jobs, np=np, ladder=ladder, rungs=tuple(rows), status=status,
                        message=message, wall_time_s=time.perf_counter() - t0)


def _verdict(rows, ladder) -> tuple[str, str]:
    ran = [r for r in rows if r.status != NOT_RUN]
    counts = {r.n_particles for r in ran if r.status == "ok"}
    ref = next(r for r in rows if r.rung.reference)
    mine = next(r for r in rows if r.rung.role == "demdt")
    if len(counts) > 1:
        listing = ", ".join(f"{r.rung.role} {r.n_particles}" for r in ran if r.status == "ok")
        return "inconsistent", f"the runs have different particle counts ({listing})"
    if ref.status != "ok":
        return "no-reference", f"the reference run ({ref.rung.role}) ended {ref.status}: {ref.message}"
    if mine.status != "ok":
        return "unstable", f"the run at demdt's step ended {mine.status}: {mine.message}"
    bad = [o for o in mine.observed if o.significant]
    if bad:
        worst = max(bad, key=lambda o: abs(o.z))
        return "differs", (f"at demdt's step {worst.name} differs from the reference by {worst.z:+.1f} sigma "
                           f"({100 * worst.relative_difference:+.1f} %)")
    return "holds", (f"demdt's step {mine.rung.time_step:.4g} s is stable and agrees with the reference "
                     f"({ref.rung.role}) within {SIGNIFICANCE:g} sigma in every observable")
