"""The rotating-drum case of `demdt verify` (issue 10, section 1, case 1): steel balls in a drum with lifters.

:class:`DrumCase` (registered as ``drum``, :mod:`demdt.verify.cases`) describes the drum (SI units), follows
the case contract of :mod:`demdt.verify.case` and writes a complete LIGGGHTS 3.8 input script for a given
time step and simulated time (:meth:`DrumCase.script`); :func:`run_drum` runs it in a temporary directory
through :meth:`demdt.engines.liggghts.LiggghtsEngine.run_input` and parses the thermo time series into a
:class:`demdt.verify.case.CaseRun` (series ``torque``, ``ke_trans``, ``ke_rot``, ``x_cm``, ``z_cm``,
``atoms``).

Set-up (written from the LIGGGHTS manual, not taken from any example script):

* ``units si``, ``atom_style granular``, ``boundary f f f`` (a ball that leaves the drum leaves the box
  and is lost: the atom count drops), ``hard_particles yes`` (LIGGGHTS requires it for E > 1e9 Pa);
  two atom types: 1 the balls, 2 the drum wall, both of the case's material.
* ``pair_style gran model hertz tangential history``; the wall is the STL of
  :func:`demdt.verify.stl.drum_mesh` loaded with ``fix mesh/surface/stress`` (torque about the drum
  axis through the origin, ``reference_point 0 0 0``) and made a wall by ``fix wall/gran model hertz
  tangential history mesh``; ``fix move/mesh rotate`` turns it about +y at the case's speed.
* The drum axis is +y, gravity is -z. With the positive rotation about +y the wall at +x moves down,
  so the charge is lifted on the -x side.
* Insertion is deterministic: the balls are created one by one with ``create_atoms 1 single`` at
  positions computed here (:meth:`DrumCase.initial_positions`): the lowest points of a cubic lattice of
  spacing 2.2 r inside the lifters' tip circle, each moved by a uniform jitter of at most 0.02 r drawn
  from ``np.random.default_rng(seed)``. Not ``fix insert/pack`` nor a LIGGGHTS random region fill:
  the count and the positions are then fixed by the case alone, identical at every time step, and the
  lattice spacing rules out initial overlaps. The balls start at rest, the drum turns from t = 0.
* ``fix nve/sphere``; thermo every sample interval: step, atom count and, averaged over every step of the
  interval by ``fix ave/time 1 N N`` (the torque is a train of impacts: an instantaneous sample would be
  mostly noise), ``compute ke`` (translational KE), ``compute erotate/sphere`` (rotational KE), the mesh
  torque about y (``f_cad[5]``, the torque the balls exert on the drum, N m) and the charge's centre of
  mass (``compute com``); ``thermo_modify lost ignore norm no``; written to ``drum.log``.
* The impact-energy spectrum (:mod:`demdt.verify.impacts`): over the last ``impact_window`` of the run,
  ``dump local`` of ``compute pair/gran/local`` and ``wall/gran/local`` every
  :attr:`DrumCase.impact_sample_interval` (the shortest contact time / :data:`SAMPLES_PER_CONTACT`, the
  same simulated interval at every step); the impacts found there give the scalar observables of
  :data:`demdt.verify.impacts.SPECTRUM_OBSERVABLES` and the histogram ``spectra["impacts"]``.
"""

from __future__ import annotations

import math
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from demdt.engines import get_engine
from demdt.errors import DemdtInputError, check_real
from demdt.laws.hertz import contact_time, hertz_coefficient
from demdt.model.contactset import ContactSet, ParticleClass, Wall
from demdt.model.materials import Material, check_restitution
from demdt.model.presets import get_preset
from demdt.verify import impacts
from demdt.verify.case import CaseRun, failed_run
from demdt.verify.cases import register
from demdt.verify.stl import drum_mesh

GRAVITY = 9.81
"""Gravitational acceleration, m/s^2 (along -z)."""

HARD_PARTICLES_MODULUS = 1e9
"""LIGGGHTS refuses Young's moduli above this (Pa) unless ``hard_particles yes`` is set."""

LATTICE_SPACING = 2.2
"""Initial lattice spacing in ball radii (a gap of 0.2 r between neighbours)."""

JITTER = 0.02
"""Largest initial displacement from the lattice point, in ball radii, per coordinate."""

BLOW_UP_FACTOR = 10.0
"""A run is "unstable" when the total kinetic energy exceeds this many times the drum's energy scale
M·(2 (omega R)^2 + 4 g R): a ball thrown off a lifter at twice the rim speed plus a fall of one diameter."""

MESH_FILE = "drum.stl"
LOG_FILE = "drum.log"
_AVERAGED = ("c_kt", "c_rke", "f_cad[5]", "c_xcm[1]", "c_xcm[3]")
_KEYWORDS = ("step", "atoms") + tuple(f"f_avg[{i}]" for i in range(1, len(_AVERAGED) + 1))
_N_COLUMNS = len(_KEYWORDS)


def _positive_int(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise DemdtInputError(name, value, f"expected an integer >= {low}")
    return int(value)


SIMULATED_TIME = 2.0
"""s: the default run, about three revolutions (12 lifter passes) at the default speed."""
QUICK_TIME = 0.6
"""s: the ``--quick`` run (CI), about one revolution."""
STARTUP_FRACTION = 0.4
"""The share of a run dropped before the steady window: the charge is lifted into its steady shape within
a quarter revolution (0.16 s at the default speed), well inside 0.4 x 0.6 s."""
IMPACT_WINDOW = 1 / 6
"""The share of a run, at its end, whose contacts are dumped for the impact spectrum (0.1 s of the quick
0.6 s run, 0.33 s of the default 2 s: about 12 500 and 42 000 samples)."""
SAMPLES_PER_CONTACT = 2.5
"""The impact sample interval is the shortest contact time (ball-ball at the top speed) over this: a
collision at the top speed spans 2.5 intervals, so it is seen at least twice; t_c falls as v^(-1/5), so
only an impact 2.5^5 ~ 100 times faster than the top speed could fall between two samples."""
MAX_IMPACT_SAMPLES = 50_000
"""The most contact samples a run dumps (0.41 s at 8.2 us; about 150 MB of text for the default drum's ~18
contacts): a longer window is cut to its last this many samples."""
IMPACT_FLOOR = 1e-3
"""Impacts below this fraction of :attr:`DrumCase.impact_threshold` are the resting charge's contacts
closing and opening again (normal speeds under ~1 cm/s): kept in the histogram, left out of the statistics."""


@register
@dataclass(frozen=True)
class DrumCase:
    """A rotating drum with lifters charged with equal balls (all lengths m, SI throughout).

    drum_radius, drum_length : radius R of the shell's vertex circle and axial length L, m.
    lifters : number of rectangular lifter bars (>= 0); lifter_height, lifter_width in m.
    segments : facets of the shell's circumference (>= 8).
    speed_fraction : rotation speed as a fraction of the critical speed omega_c = sqrt(g / (R - r)),
        in (0, 2].
    material : the balls' and the wall's material (default: the ``steel`` preset).
    ball_radius : r, m; n_balls : number of balls (>= 1).
    friction, restitution : ball–ball and ball–wall; ``None`` takes the material's.
    seed : the seed of the initial jitter (an integer >= 0).
    impact_window : the share of the run, at its end, sampled for the impact spectrum, in (0, 1 -
        startup_fraction].
    """

    drum_radius: float = 0.06
    drum_length: float = 0.03
    lifters: int = 4
    lifter_height: float = 0.008
    lifter_width: float = 0.006
    segments: int = 48
    speed_fraction: float = 0.75
    material: Material = field(default_factory=lambda: get_preset("steel"))
    ball_radius: float = 0.004
    n_balls: int = 60
    friction: float | None = None
    restitution: float | None = None
    seed: int = 12345
    impact_window: float = IMPACT_WINDOW

    name: ClassVar[str] = "drum"
    description: ClassVar[str] = ("rotating drum with lifters, steel balls, mesh walls (STL), fix move/mesh "
                                  "rotate: drive torque and kinetic energies")
    observables: ClassVar[dict] = {
        "torque": "torque of the balls on the drum about its axis (the drive torque's reaction, power draw "
                  "= -torque x omega), N m",
        "ke_trans": "translational kinetic energy of the charge, J",
        "ke_rot": "rotational kinetic energy of the charge, J",
        **impacts.SPECTRUM_OBSERVABLES,
        "impact_fraction": "fraction of impacts above m g d (a ball dropped by its own diameter)",
    }
    startup_fraction: ClassVar[float] = STARTUP_FRACTION

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)
        set_("drum_radius", check_real("drum_radius", self.drum_radius, low=0.0))
        set_("drum_length", check_real("drum_length", self.drum_length, low=0.0))
        set_("lifters", _positive_int("lifters", self.lifters, 0))
        set_("segments", _positive_int("segments", self.segments, 8))
        set_("speed_fraction", check_real("speed_fraction", self.speed_fraction, low=0.0, high=2.0))
        if not isinstance(self.material, Material):
            raise DemdtInputError("material", self.material, "expected a demdt Material")
        set_("ball_radius", check_real("ball_radius", self.ball_radius, low=0.0,
                                       high=0.25 * min(self.drum_radius, self.drum_length)))
        set_("n_balls", _positive_int("n_balls", self.n_balls, 1))
        if self.friction is not None:
            set_("friction", check_real("friction", self.friction, low=0.0, low_open=False))
        if self.restitution is not None:
            set_("restitution", check_restitution(self.restitution))
        set_("seed", _positive_int("seed", self.seed, 0))
        set_("impact_window", check_real("impact_window", self.impact_window, low=0.0, high=1 - STARTUP_FRACTION))
        if self.lifters:
            set_("lifter_height", check_real("lifter_height", self.lifter_height, low=0.0,
                                             high=0.5 * self.drum_radius, high_open=True))
            set_("lifter_width", check_real("lifter_width", self.lifter_width, low=0.0,
                                            high=self.drum_radius, high_open=True))
        gap = self.drum_radius * (1 - math.cos(math.pi / self.segments))
        if gap >= self.ball_radius:
            raise DemdtInputError("segments", self.segments,
                                  f"too few: the facets leave gaps of {gap:.3g} m behind the lifters, "
                                  f"not below the ball radius {self.ball_radius:.3g} m")
        self.initial_positions()   # enough room for n_balls, or a DemdtInputError

    # -- the case contract (demdt.verify.case) ---------------------------------------------------
    @property
    def n_particles(self) -> int:
        return self.n_balls

    def contacts(self) -> ContactSet:
        """Ball-ball and ball-wall (the drum shell and lifters), with the case's restitution and friction."""
        ball = ParticleClass(f"{self.material.name or 'ball'} ball R={self.ball_radius:g} m", self.material,
                             self.ball_radius)
        wall = Wall(f"drum ({self.material.name or 'wall'})", self.material)
        return ContactSet([ball], [wall], restitution=lambda a, b: self.restitution,
                          friction=lambda a, b: self.friction)

    def speed_range(self) -> tuple[float, float]:
        """(v_min, v_max), m/s. v_max = omega R + sqrt((omega R)^2 + 4 g R): a ball thrown off a lifter at the
        rim speed omega R falls at most one diameter 2R and meets the shell coming towards it at the rim
        speed. v_min = v_max / 10: the slow contacts of the rolling bed (the Hertz error depends on dt / t_c(v)
        and t_c grows as v^(-1/5), so the lower end hardly binds)."""
        w_r = self.angular_velocity * self.drum_radius
        v_max = w_r + math.sqrt(w_r ** 2 + 4 * GRAVITY * self.drum_radius)
        return 0.1 * v_max, v_max

    def default_time(self, quick: bool) -> float:
        """:data:`QUICK_TIME` or :data:`SIMULATED_TIME`, s."""
        return QUICK_TIME if quick else SIMULATED_TIME

    def run(self, time_step: float, simulated_time: float, *, np: int = 1, timeout: float = 600.0) -> CaseRun:
        """:func:`run_drum` of this case."""
        return run_drum(self, time_step, simulated_time, processes=np, timeout=timeout)

    # -- derived quantities ------------------------------------------------------------------
    @property
    def pair_friction(self) -> float:
        return self.material.friction if self.friction is None else self.friction

    @property
    def pair_restitution(self) -> float:
        return self.material.restitution if self.restitution is None else self.restitution

    @property
    def critical_speed(self) -> float:
        """omega_c = sqrt(g / (R - r)), rad/s: the ball at the wall just stays on it at the top."""
        return math.sqrt(GRAVITY / (self.drum_radius - self.ball_radius))

    @property
    def angular_velocity(self) -> float:
        """omega = speed_fraction · omega_c, rad/s, about +y."""
        return self.speed_fraction * self.critical_speed

    @property
    def charge_mass(self) -> float:
        """Total ball mass M, kg."""
        return self.n_balls * self.material.sphere_mass(self.ball_radius)

    @property
    def energy_scale(self) -> float:
        """M (2 (omega R)^2 + 4 g R), J: see :data:`BLOW_UP_FACTOR`."""
        w_r = self.angular_velocity * self.drum_radius
        return self.charge_mass * (2 * w_r ** 2 + 4 * GRAVITY * self.drum_radius)

    @property
    def impact_sample_interval(self) -> float:
        """tau_s = min t_c / :data:`SAMPLES_PER_CONTACT`, s: t_c the Hertz duration
        (:func:`demdt.laws.hertz.contact_time`) of the ball-ball and ball-wall contacts at the top speed."""
        v = self.speed_range()[1]
        return min(contact_time(p.effective_mass, hertz_coefficient(p.effective_youngs_modulus, p.effective_radius),
                                v) for p in self.contacts().pairs()) / SAMPLES_PER_CONTACT

    @property
    def impact_threshold(self) -> float:
        """m g d, J: the energy of a ball dropped by its own diameter (``impact_fraction``'s threshold)."""
        return self.material.sphere_mass(self.ball_radius) * GRAVITY * 2 * self.ball_radius

    def impact_laws(self) -> tuple:
        """(ball-ball, ball-wall) :class:`demdt.verify.impacts.NormalLaw`."""
        ball, wall = self.contacts().pairs()
        return impacts.NormalLaw.of_pair(ball), impacts.NormalLaw.of_pair(wall)

    def impact_edges(self) -> np.ndarray:
        """The histogram's energies, J: 4 bins a decade from 1e-8 to 1e2 x :attr:`impact_threshold`."""
        return self.impact_threshold * 10.0 ** (np.arange(-32, 9) / 4)

    def mesh(self):
        return drum_mesh(self.drum_radius, self.drum_length, self.segments, self.lifters,
                         self.lifter_height, self.lifter_width)

    def initial_positions(self) -> np.ndarray:
        """The balls' start positions ``(n_balls, 3)``, m (see the module docstring)."""
        r = self.ball_radius
        r_free = self.drum_radius * math.cos(math.pi / self.segments) - (self.lifter_height if self.lifters else 0.0)
        r_max = r_free - 1.5 * r
        s = LATTICE_SPACING * r
        nx = int(r_max // s)
        ys = np.arange(1.5 * r, self.drum_length - 1.5 * r + 1e-12 * s, s)
        grid = [(i * s, y, k * s) for i in range(-nx, nx + 1) for k in range(-nx, nx + 1) for y in ys
                if math.hypot(i * s, k * s) <= r_max]
        if len(grid) < self.n_balls:
            raise DemdtInputError("n_balls", self.n_balls,
                                  f"at most {len(grid)} balls of radius {r:.3g} m fit this drum's start lattice")
        grid.sort(key=lambda p: (p[2], p[0], p[1]))
        pos = np.array(grid[: self.n_balls])
        rng = np.random.default_rng(self.seed)
        return pos + rng.uniform(-JITTER * r, JITTER * r, size=pos.shape)

    # -- the input script ------------------------------------------------------------------------
    def script(self, time_step: float, simulated_time: float, sample_interval: float) -> str:
        """A complete LIGGGHTS 3.8 input script (reads ``drum.stl`` from its directory, logs to ``drum.log``)."""
        steps, every = _steps(time_step, simulated_time, sample_interval)
        window, impact_every = self._impact_steps(time_step, steps, every)
        m = self.material
        e, mu = self.pair_restitution, self.pair_friction
        R, L, h = self.drum_radius, self.drum_length, self.lifter_height if self.lifters else 0.0
        pad = 0.1 * R
        lines = [
            f"log {LOG_FILE}",
            "units si",
            "atom_style granular",
            "atom_modify map array",
            "boundary f f f",
            "newton off",
            "communicate single vel yes",
        ]
        if m.youngs_modulus > HARD_PARTICLES_MODULUS:
            lines.append("hard_particles yes")
        lines += [
            f"region domain block {-R - pad:.9g} {R + pad:.9g} {-h - pad:.9g} {L + h + pad:.9g} "
            f"{-R - pad:.9g} {R + pad:.9g} units box",
            "create_box 2 domain",
            f"neighbor {self.ball_radius:.9g} bin",
            "neigh_modify delay 0",
            f"fix m1 all property/global youngsModulus peratomtype {m.youngs_modulus:.12g} {m.youngs_modulus:.12g}",
            f"fix m2 all property/global poissonsRatio peratomtype {m.poisson_ratio:.12g} {m.poisson_ratio:.12g}",
            "fix m3 all property/global coefficientRestitution peratomtypepair 2 " + " ".join([f"{e:.12g}"] * 4),
            "fix m4 all property/global coefficientFriction peratomtypepair 2 " + " ".join([f"{mu:.12g}"] * 4),
            "pair_style gran model hertz tangential history",
            "pair_coeff * *",
            f"timestep {time_step:.12g}",
            f"fix gravi all gravity {GRAVITY} vector 0.0 0.0 -1.0",
            f"fix cad all mesh/surface/stress file {MESH_FILE} type 2 reference_point 0 0 0",
            "fix walls all wall/gran model hertz tangential history mesh n_meshes 1 meshes cad",
        ]
        lines += [f"create_atoms 1 single {x:.12g} {y:.12g} {z:.12g} units box" for x, y, z in self.initial_positions()]
        lines += [
            f"set group all diameter {2 * self.ball_radius:.12g}",
            f"set group all density {m.density:.12g}",
            "fix integr all nve/sphere",
            f"fix rot all move/mesh mesh cad rotate origin 0 0 0 axis 0 1 0 period {2 * math.pi / self.angular_velocity:.12g}",
            "compute kt all ke",
            "compute rke all erotate/sphere",
            "compute xcm all com",
            f"fix avg all ave/time 1 {every} {every} " + " ".join(_AVERAGED),
            "thermo_style custom " + " ".join(_KEYWORDS),
            "thermo_modify lost ignore norm no",
            f"thermo {every}",
            *impacts.sampling_lines(impact_every, steps - window),
            f"run {steps}",
        ]
        return "\n".join(lines) + "\n"

    def _impact_steps(self, time_step: float, steps: int, every: int) -> tuple[int, int]:
        """(the spectrum window's steps, from a multiple of the thermo interval to the end, at most
        :data:`MAX_IMPACT_SAMPLES` samples; its dump interval, steps)."""
        impact_every = max(1, round(self.impact_sample_interval / time_step))
        start = min(steps // every, round((1 - self.impact_window) * steps / every)) * every
        start = max(start, -(-(steps - MAX_IMPACT_SAMPLES * impact_every) // every) * every)
        window = steps - start
        if window // impact_every < 2:
            raise DemdtInputError("impact_window", self.impact_window,
                                  f"gives {window // impact_every} contact samples for this run; at least 2")
        return window, impact_every


def _steps(time_step: float, simulated_time: float, sample_interval: float) -> tuple[int, int]:
    dt = check_real("time_step", time_step, low=0.0)
    t = check_real("simulated_time", simulated_time, low=0.0)
    ts = check_real("sample_interval", sample_interval, low=0.0, high=t)
    if ts < dt:
        raise DemdtInputError("sample_interval", sample_interval, f"must be at least the time step {dt:.6g} s")
    steps = max(1, round(t / dt))
    if steps > 50_000_000:
        raise DemdtInputError("time_step", time_step, f"gives {steps} steps for {t:.6g} s; at most 5e7")
    return steps, max(1, round(ts / dt))


def parse_thermo(text: str) -> np.ndarray:
    """The thermo rows ``(n, 7)`` of a drum log (step, atoms, then the interval means of KE_trans, KE_rot,
    torque, x_cm, z_cm); nan and inf are kept as floats."""
    rows, inside = [], False
    for line in text.splitlines():
        words = line.split()
        if len(words) == _N_COLUMNS and words[:2] == ["Step", "Atoms"]:
            inside = True
            continue
        if inside:
            if len(words) != _N_COLUMNS:
                inside = False
                continue
            try:
                rows.append([float(w) for w in words])
            except ValueError:
                inside = False
    return np.array(rows, dtype=float).reshape(-1, _N_COLUMNS)


def run_drum(case: DrumCase, time_step: float, simulated_time: float, *, sample_interval: float | None = None,
             timeout: float = 600.0, processes: int = 1, engine=None) -> CaseRun:
    """Run ``case`` in LIGGGHTS at ``time_step`` (s) for ``simulated_time`` (s) in a temporary directory
    (``processes`` > 1: under ``mpirun -np processes``).

    ``sample_interval`` (s; default simulated_time / 400) is rounded to a whole number of steps.
    Status (:data:`demdt.verify.case.CASE_STATUSES`): ``lost-atoms`` when the atom count falls,
    ``unstable`` for a non-finite value or a total kinetic energy above :data:`BLOW_UP_FACTOR` x
    :attr:`DrumCase.energy_scale`, ``failed`` when LIGGGHTS stops with an error or its output ends early."""
    sample_interval = simulated_time / 400 if sample_interval is None else sample_interval
    text = case.script(time_step, simulated_time, sample_interval)
    eng = engine if engine is not None else get_engine("liggghts")

    def result(status, message, data, wall):
        names = ("atoms", "ke_trans", "ke_rot", "torque", "x_cm", "z_cm")
        return CaseRun(time_step=time_step, status=status, message=message, n_particles=case.n_balls,
                       wall_time_s=wall, time=data[:, 0] * time_step,
                       series={n: data[:, k + 1] for k, n in enumerate(names)})

    with tempfile.TemporaryDirectory(prefix="demdt-drum-") as tmp:
        case.mesh().write(os.path.join(tmp, MESH_FILE))
        t0 = time.perf_counter()
        try:
            proc = eng.run_input(text, tmp, timeout=timeout, np=processes)
        except subprocess.TimeoutExpired:
            return failed_run(time_step, "timed-out", f"LIGGGHTS did not finish within {timeout:.0f} s", case.n_balls)
        except OSError as exc:
            return failed_run(time_step, "failed", str(exc), case.n_balls)
        wall = time.perf_counter() - t0
        log = os.path.join(tmp, LOG_FILE)
        data = parse_thermo(open(log).read() if os.path.exists(log) else proc.stdout)
        dumps = [Path(tmp, f).read_text() if Path(tmp, f).exists() else "" for f in (impacts.PAIR_DUMP, impacts.WALL_DUMP)]
    out = proc.stdout + proc.stderr
    if proc.returncode != 0 or "ERROR" in out:
        err = next((ln.strip() for ln in out.splitlines() if "ERROR" in ln), f"exit status {proc.returncode}")
        return result("failed", err, data, wall)
    steps, _ = _steps(time_step, simulated_time, sample_interval)
    if len(data) == 0 or data[-1, 0] != steps:
        return result("failed", f"the thermo output stops before step {steps}", data, wall)
    if not np.all(np.isfinite(data)):
        bad = int(np.argmin(np.all(np.isfinite(data), axis=1)))
        return result("unstable", f"a non-finite value at t = {data[bad, 0] * time_step:.6g} s", data, wall)
    lost = np.nonzero(data[:, 1] != case.n_balls)[0]
    if lost.size:
        i = lost[0]
        return result("lost-atoms", f"{case.n_balls - int(data[i, 1])} of {case.n_balls} balls lost by "
                      f"t = {data[i, 0] * time_step:.6g} s", data, wall)
    ke = data[:, 2] + data[:, 3]
    limit = BLOW_UP_FACTOR * case.energy_scale
    if ke.max() > limit:
        i = int(np.argmax(ke > limit))
        return result("unstable", f"kinetic energy {ke[i]:.3g} J above {limit:.3g} J at "
                      f"t = {data[i, 0] * time_step:.6g} s", data, wall)
    run = result("ok", "", data, wall)
    try:
        return spectrum_run(case, run, *dumps)
    except DemdtInputError as exc:
        return result("failed", f"the contact dumps: {exc}", data, wall)


def spectrum_run(case: DrumCase, run: CaseRun, pair_dump: str, wall_dump: str) -> CaseRun:
    """``run`` with the impact spectrum of the text of its two contact dumps (:mod:`demdt.verify.impacts`):
    the scalars, standard errors and plateaus of :func:`~demdt.verify.impacts.spectrum_statistics` (impacts above
    :data:`IMPACT_FLOOR` x the threshold) and ``spectra["impacts"]``, the histogram of every impact
    (:meth:`DrumCase.impact_edges`) with the analysis time ``analysis_s``."""
    t0 = time.perf_counter()
    found = impacts.find_impacts(impacts.read_local_dump(pair_dump, impacts.PAIR_DUMP),
                                 impacts.read_local_dump(wall_dump, impacts.WALL_DUMP), run.time_step,
                                 *case.impact_laws())
    value, err, plateau = impacts.spectrum_statistics(found, case.impact_threshold,
                                                      floor=IMPACT_FLOOR * case.impact_threshold)
    hist = impacts.histogram(found, case.impact_edges())
    hist.update(threshold_J=case.impact_threshold, floor_J=IMPACT_FLOOR * case.impact_threshold,
                analysis_s=time.perf_counter() - t0)
    return replace(run, scalars={**run.scalars, **value}, scalar_stderr={**run.scalar_stderr, **err},
                   scalar_plateau={**run.scalar_plateau, **plateau}, spectra={**run.spectra, "impacts": hist})
