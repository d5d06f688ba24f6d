"""What a ``demdt verify`` case is and what one of its runs returns (the contract of docs/verify.md).

A case (the built-in ``drum``, ``hopper``, ``bed``, or a user's LIGGGHTS script) is a frozen dataclass in SI
units that provides:

* ``name`` (ClassVar): its registry key (:mod:`demdt.verify.cases`); ``description`` (ClassVar): one line;
* ``observables`` (ClassVar or attribute): observable name -> "what it is, unit". A name that is a key of a
  run's ``series`` is compared as the block average over the steady window (:mod:`demdt.verify.stats`);
  a name that is a key of its ``scalars`` as that one number per run;
* ``contacts()`` -> :class:`demdt.model.contactset.ContactSet`: what ``demdt recommend`` must cover;
* ``speed_range()`` -> (v_min, v_max), m/s: the impact speeds of the case, the reason in its docstring;
* ``default_time(quick)`` -> simulated time, s (``quick``: the CI ``--quick`` run);
* ``run(time_step, simulated_time, *, np=1, timeout)`` -> :class:`CaseRun`.

Optional, read where present: ``n_particles`` (the particle count, known before running: the ladder's cost
estimate uses it) and ``startup_fraction`` (the share of a run dropped before the steady window, default
:data:`demdt.verify.stats.DEFAULT_STARTUP_FRACTION`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

CASE_STATUSES = ("ok", "lost-atoms", "unstable", "failed", "timed-out")
"""How a run ended: ``ok``; ``lost-atoms`` (the particle count fell); ``unstable`` (a non-finite value or an
energy blow-up); ``failed`` (the engine stopped with an error or its output ends early); ``timed-out``."""


@dataclass(frozen=True)
class CaseRun:
    """One run of a case at one time step (SI units).

    time_step : s. status : one of :data:`CASE_STATUSES`; message says why when it is not ``ok``.
    n_particles : the particle count the run had (the same at every step of a ladder: same initial state).
    wall_time_s : the run's wall-clock time, s (NaN when it did not start).
    time : s, one entry per sample; series : observable -> per-sample values (same length as ``time``);
    scalars : observables that are one number per run; scalar_stderr : the standard error of a scalar
    where the case can estimate one (e.g. from a fit), else absent; scalar_plateau : False for a scalar
    whose standard error is a lower bound (it still grows with the block length), absent otherwise; spectra : name -> a JSON-able
    histogram of per-event output (the drum's impact energies: :func:`demdt.verify.impacts.histogram`),
    shown in the report, not compared.
    """

    time_step: float
    status: str
    message: str
    n_particles: int
    wall_time_s: float
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    series: dict = field(default_factory=dict)
    scalars: dict = field(default_factory=dict)
    scalar_stderr: dict = field(default_factory=dict)
    scalar_plateau: dict = field(default_factory=dict)
    spectra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in CASE_STATUSES:
            raise ValueError(f"CaseRun.status {self.status!r} is not one of {', '.join(CASE_STATUSES)}")

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def failed_run(time_step: float, status: str, message: str, n_particles: int = 0,
               wall_time_s: float = math.nan) -> CaseRun:
    """A run that produced no usable output (status and one-line message)."""
    return CaseRun(time_step=time_step, status=status, message=message, n_particles=n_particles,
                   wall_time_s=wall_time_s)
