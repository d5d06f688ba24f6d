"""The cases one pair is searched over and their metric errors, for many time steps at once.

A pair's cases are impact speeds |V| x impact angles theta (from the normal) x contact phases: the
normal approach speed is V_n = |V| cos theta and the relative tangential velocity of the centres
u = |V| sin theta (frame of docs/oblique.md), with the initial spins given. The case axis of the
arrays below is speeds x angles flattened (speed-major); at one angle 0 it is the speeds alone, the
head-on search of before.

Errors come from :mod:`demdt.metrics` (one definition per metric). A metric set of ``normal``
metrics only (restitution, peak force, max overlap, contact duration) is simulated with the head-on
kernel at V_n: with a fixed normal the normal motion does not feel the tangential one, so that is
the same collision, and it keeps the head-on numbers exact. Tangential metrics run the oblique
kernel (:func:`demdt.collide` with ``tangential_velocity`` and spins) against the dt -> 0
limit of each case (:func:`demdt.metrics.kernel_reference`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import metrics as M
from ..batch import collide
from ..errors import DemdtInputError
from ..integrators import stability_limit

DENSE_FACTOR = 16
REFINE_POINTS = 33
SCAN_RATIO = 1.02
SCAN_RATIO_FIXED_PHASE = 1.001  # a fixed phase makes alpha(dt) a saw-tooth (a tooth per contact step): scan finely


class Evaluator:
    """Worst-case (or mean) error of one pair over its cases and phases, for many dt at once.

    metrics: the names the step is held to (the worst of them binds). Reports of every other
    metric use :meth:`metric_errors`.
    """

    def __init__(self, pair, lawobj, opts, speeds, angles_deg, spins, phases, phase_mode, metrics):
        self.pair, self.law, self.opts = pair, lawobj, opts
        self.speeds, self.angles = np.asarray(speeds, float), np.asarray(angles_deg, float)
        self.spin_a, self.spin_b = spins
        if pair.is_wall and self.spin_b != 0.0:
            raise DemdtInputError("spin_b", self.spin_b, "must be 0 with a wall: walls do not rotate (the spin of "
                                  "sphere b applies to sphere-sphere contacts only)")
        self.phases, self.phase_mode, self.metrics = phases, phase_mode, tuple(metrics)
        rad = np.radians(self.angles)
        self.case_speed = np.repeat(self.speeds, len(self.angles))
        self.case_angle = np.tile(self.angles, len(self.speeds))
        self.normal_velocity = np.repeat(self.speeds, len(self.angles)) * np.tile(np.cos(rad), len(self.speeds))
        self.tangential_velocity = np.repeat(self.speeds, len(self.angles)) * np.tile(np.sin(rad), len(self.speeds))
        self.normal_velocity[self.case_angle == 0.0] = self.case_speed[self.case_angle == 0.0]  # exact head-on
        self.constants = lawobj.constants(pair, no_tension=opts["no_tension"], damping=opts["damping"],
                                          stiffness=opts["stiffness"], stiffness_rule=opts["stiffness_rule"],
                                          characteristic_velocity=opts["characteristic_velocity"])
        self.contact_times = np.array([lawobj.contact_time(pair, self.constants, v) for v in self.normal_velocity])
        fixed = not isinstance(phase_mode, str)
        self.scan_ratio = SCAN_RATIO_FIXED_PHASE if fixed else SCAN_RATIO
        self.dense_phases = phases if fixed else np.arange(DENSE_FACTOR * len(phases)) / (DENSE_FACTOR * len(phases))
        self._reference = self._normal_reference = None
        normal_only = all(M.get_metric(n).kind == M.NORMAL_KIND for n in self.metrics)
        # a normal metric depends on V_n only: search the first angle's cases, verify the answer on all
        self.search_cases = (np.nonzero(self.case_angle == self.angles[0])[0] if normal_only
                             else np.arange(len(self.case_angle)))

    @property
    def oblique(self) -> bool:
        """Whether any case has tangential motion (an angle > 0 or a spin)."""
        return bool(np.any(self.tangential_velocity != 0.0) or self.spin_a != 0.0 or self.spin_b != 0.0)

    def case(self, index) -> tuple[float, float]:
        """(impact speed m/s, impact angle degrees) of case ``index``."""
        return float(self.case_speed[index]), float(self.case_angle[index])

    @property
    def reference(self) -> M.Outcome:
        """The dt -> 0 outcome of every case with its tangential motion (computed once, on first use),
        shape (1, cases, 1): :func:`demdt.metrics.kernel_reference`."""
        if self._reference is None:
            self._reference = M.kernel_reference(self.pair, self.opts, self.normal_velocity[None, :, None],
                                                 self.tangential_velocity[None, :, None], self.spin_a, self.spin_b,
                                                 self.normal_reference)
        return self._reference

    @property
    def normal_reference(self) -> M.Outcome:
        """The dt -> 0 head-on collision of the law at every case's V_n (what the normal metrics compare
        with; no ODE of the tangential motion), shape (1, cases, 1)."""
        if self._normal_reference is None:
            outs = [M.outcome_of_continuous(self.law.continuous(self.pair, self.constants, vn), self.pair, vn)
                    for vn in self.normal_velocity]
            self._normal_reference = M.stack(outs, (1, len(outs), 1))
        return self._normal_reference

    def stability_limit(self, integrator, velocity):
        """The integrator's stability limit (s) for the stiffest contact of this pair up to ``velocity``:
        the normal mode and, when a case has tangential motion and the pair friction (mu > 0), the
        tangential-rotational mode of the contact point, with k_t/k_n at the largest overlap, k_n the
        slope of the law's elastic force there (Mindlin: 4 G*/E* at any overlap, linear: the stiffness
        ratio; the integrators' own analysis)."""
        k_n = self.law.max_tangent_stiffness(self.pair, self.constants, velocity)
        omega0 = math.sqrt(k_n / self.pair.effective_mass)
        ratio = 0.0
        if self.oblique and self.pair.friction > 0.0:
            from ..laws.tangential import tangential_constants, tangential_stiffness

            tc = tangential_constants(self.pair, self.constants, self.pair.friction,
                                      stiffness_ratio=self.opts.get("tangential_stiffness_ratio"))
            d = self.law.continuous(self.pair, self.constants, velocity).max_overlap
            h = 1e-6 * d

            def elastic(x):
                return float(self.law.module.force(x, 0.0, self.constants.stiffness, 0.0, False))
            slope = (elastic(d + h) - elastic(d - h)) / (2.0 * h)
            ratio = tangential_stiffness(tc.stiffness_coefficient, tc.stiffness_exponent, d) / slope
        return stability_limit(integrator, omega0, self.constants.damping_ratio, ratio)

    # -- simulation ------------------------------------------------------------------------
    def collisions(self, dts, phases=None, tangential=False, cases=None):
        """The collisions of this pair, shape (len(dts), cases, phases) (``cases``: indices, default
        all); ``tangential``: the oblique kernel with the cases' tangential velocities and spins, else
        the head-on kernel at V_n."""
        ph = self.phases if phases is None else phases
        c = slice(None) if cases is None else cases
        dts = np.asarray(dts, dtype=float)
        extra = {}
        if tangential:
            extra = dict(tangential_velocity=self.tangential_velocity[c][None, :, None], spin_a=self.spin_a,
                         spin_b=self.spin_b)
        return collide(pair=self.pair, velocity=self.normal_velocity[c][None, :, None], dt=dts[:, None, None],
                       phase=ph[None, None, :], **self.opts, **extra)

    def metric_errors(self, dts, phases=None, names=None, cases=None) -> dict[str, M.MetricError]:
        """Every metric of ``names`` (default: all) per dt, case (``cases``: indices, default all) and phase."""
        names = list(M.METRICS) if names is None else list(names)
        tangential = self.oblique and any(M.get_metric(n).kind == M.TANGENTIAL_KIND for n in names)
        res = self.collisions(dts, phases, tangential=tangential, cases=cases)
        sim = M.outcome_of_results(res, self.pair.radius_a, 0.0 if self.pair.is_wall else self.pair.radius_b)
        if tangential:
            ref = self.reference
        else:  # normal metrics only, or no case with tangential motion: the head-on batch is the outcome
            ref = self.normal_reference if any(n != "restitution" for n in names) else sim
        if cases is not None and ref is not sim:
            ref = M.take_cases(ref, cases)
        return {n: M.error(n, sim, ref) for n in names}

    def errors(self, dts, phases=None, names=None, cases=None):
        """The worst error (%) of the metric set per dt (array (len(dts),)) over ``cases`` (default:
        the search cases) plus the binding case index and phase per dt. Not-applicable cases never
        bind; unfinished ones always do."""
        ph = self.phases if phases is None else phases
        cases = self.search_cases if cases is None else cases
        errs = self.metric_errors(dts, ph, self.metrics if names is None else names, cases)
        err = np.max(np.stack([M.worst(e) for e in errs.values()]), axis=0)
        worst, arg_case, worst_phase = reduce_worst(err, ph, self.phase_mode)
        return worst, cases[arg_case], worst_phase

    def robust_error(self, dt, names=None):
        """(error %, case index, phase) at one dt over every case: dense phases, then a local
        refinement around the worst."""
        every = np.arange(len(self.case_angle))
        e, c, ph = self.errors([dt], self.dense_phases, names, every)
        if self.phase_mode != "worst" or len(self.dense_phases) < 2:
            return float(e[0]), int(c[0]), float(ph[0])
        width = 1.0 / len(self.dense_phases)
        local = (ph[0] + width * np.linspace(-1.0, 1.0, REFINE_POINTS)) % 1.0
        e2, c2, ph2 = self.errors([dt], local, names, every)
        if e2[0] > e[0]:
            return float(e2[0]), int(c2[0]), float(ph2[0])
        return float(e[0]), int(c[0]), float(ph[0])

    def applicable(self, name) -> bool:
        """Whether metric ``name`` applies to any case of this pair (its reference is defined)."""
        if M.get_metric(name).kind == M.NORMAL_KIND:
            return True
        if not self.oblique:
            return False
        _, ok = M.get_metric(name).error_of(self.reference, self.reference)
        return bool(np.any(ok))


def reduce_worst(err, phases, phase_mode):
    """(worst error per dt, its case index, its phase) of an array (dts, cases, phases): the worst
    (or the mean, ``phase_mode`` mean) over phases, then the worst over cases."""
    if phase_mode == "mean":
        per_case = err.mean(axis=2)
        arg_phase = np.zeros(per_case.shape, dtype=int)
    else:
        arg_phase = err.argmax(axis=2)
        per_case = np.take_along_axis(err, arg_phase[..., None], axis=2)[..., 0]
    arg_case = per_case.argmax(axis=1)
    n = np.arange(err.shape[0])
    return per_case[n, arg_case], arg_case, phases[arg_phase[n, arg_case]]
