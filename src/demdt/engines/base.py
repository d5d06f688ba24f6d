"""Common interface of the real-engine adapters (LIGGGHTS, LAMMPS).

An adapter sets up exactly the collision that :func:`demdt.collide` simulates and runs it in
the engine:

* sphere a at x = 0 moving in +x with v_a, sphere b at x = R_a + R_b + gap with v_b, both from
  :meth:`demdt.Pair.split_velocity` (centre-of-mass frame); or, for a wall, the wall face at
  x = R_a + gap and v_a = v;
* no gravity; head-on (no ``friction`` given) the tangential force is zero throughout;
* oblique (``friction`` given, issue 9 frame, docs/oblique.md): the relative tangential velocity
  u = v_a,y - v_b,y is split like the normal one (a moves +y, b -y; a wall does not move) and the
  spins omega_a, omega_b about +z are set; the engine's tangential history model with Coulomb
  coefficient ``friction`` acts;
* the engine's own integrator (velocity Verlet, ``fix nve/sphere``, in both), forces computed at
  set-up (t = 0);
* enough steps for the spheres to separate (estimated from the contact time, retried with
  more steps if the contact had not ended).

It then reads the final positions, velocities and spins back with 17 significant digits and
returns e = (v_b - v_a) / (v_a0 - v_b0) (lab x) and, oblique, the velocities along y and the
spins.

Law names are demdt's (:func:`demdt.laws.get_law`); each adapter maps them to the engine's own
models. What an engine does differently (its integrator, damping, stiffness, no-tension and wall
handling, quirks) it declares once as :class:`EngineTraits`; code that must treat an engine
differently reads the traits, never the engine's name. See docs/engines.md for the formulas.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace

from ..errors import DemdtInputError, check_choice, check_real
from ..laws import damping_ratio_from_restitution, get_law
from ..model.pair import Pair

STATUS_OK = "ok"
STATUS_NOT_SEPARATED = "not_separated"
STATUS_ENGINE_ERROR = "engine_error"
STATUS_TIMEOUT = "timeout"
STATUS_NOT_INSTALLED = "not_installed"


@dataclass(frozen=True)
class TouchingContact:
    """Quirk: the engine's wall counts exact touching (overlap == 0) as contact, and for ``laws`` the
    force is not zero there (the hooke dashpot acts on the approach speed at t = 0; demdt's kernel
    starts the contact only at overlap > 0). A run whose contact starts exactly on a step then
    differs from demdt's; a gap off the step grid avoids that tie (docs/engines.md).

    off_grid_phase: the gap, in steps of travel (gap = phase v dt), that plain validation uses
        when no gap is given.
    touch_phase: the phase at which a requested phase 0 is run instead (in demdt and the engine
        alike) when the recommended step is checked; small, so the run stays next to phase 0.
    """

    laws: tuple[str, ...]
    off_grid_phase: float
    touch_phase: float


@dataclass(frozen=True)
class EngineTraits:
    """What an engine adapter runs, declared once per engine (class attribute ``traits``).

    integrator: demdt's name (:mod:`demdt.integrators`) of the engine's time integration;
        ``integrator_command`` is the fix style that runs it (``fix ID all <integrator_command>``).
    damping: demdt's damping rule (:data:`demdt.laws.DAMPING_RULES`) the engine applies.
    laws: demdt law names (:data:`demdt.laws.LAWS`) the adapter can run.
    stiffness_rules: linear stiffness rules the adapter applies itself when no stiffness is given
        (:func:`make_setup`); any other rule reaches the engine as an explicit stiffness.
    stiffness: how a linear stiffness reaches the engine.
    no_tension: the engine option that gives demdt's ``no_tension``.
    wall: how the engine models the flat wall.
    tangential_engine: demdt's name of the engine's tangential variant (cap rule, damping, lever
        arms: :func:`demdt.laws.tangential.tangential_constants`, ``collide(tangential_engine=...)``).
    tangential: the engine's tangential model per law.
    pair_geometry: demdt's ``geometry`` that reproduces the engine for sphere pairs (the engines'
        normal turns with the line of centres).
    wall_touching: the wall's touching quirk, or None when the engine has none.
    """

    integrator: str
    integrator_command: str
    damping: str
    laws: tuple[str, ...]
    stiffness_rules: tuple[str, ...]
    stiffness: str
    no_tension: str
    wall: str
    tangential_engine: str
    tangential: str
    pair_geometry: str = "turning-normal"
    wall_touching: TouchingContact | None = None


@dataclass(frozen=True)
class EngineResult:
    """Outcome of one engine run (SI).

    restitution: e = (v_b - v_a)/(v_a0 - v_b0) from the final velocities (nan unless status ok).
    velocity_a, velocity_b: final x-velocities (m/s); velocity_b is 0 for a wall.
    velocity_y_a, velocity_y_b: final y-velocities (m/s; 0 head-on and for a wall).
    spin_a, spin_b: final spins about +z (rad/s; 0 for a wall).
    contact_steps: steps that ended with overlap > 0 (as ``collide``'s ``contact_steps``; -1 if the
        engine did not report it); the contact lasted about contact_steps x dt.
    wall_time_s: wall-clock time of the run, including engine start-up for a subprocess.
    loop_time_s: the engine's own time for the integration loop, where it reports one.
    steps: time steps the engine ran.
    status: "ok", "not_separated", "engine_error", "timeout" or "not_installed".
    """

    restitution: float
    velocity_a: float
    velocity_b: float
    wall_time_s: float
    steps: int
    status: str
    message: str = ""
    loop_time_s: float = math.nan
    final_overlap: float = math.nan
    engine: str = ""
    script: str = field(default="", repr=False)
    velocity_y_a: float = 0.0
    velocity_y_b: float = 0.0
    spin_a: float = 0.0
    spin_b: float = 0.0
    contact_steps: int = -1

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK

    @property
    def normal_velocity_after(self) -> float:
        """v_a,x - v_b,x after the run (m/s, lab x): the field of ``collide``'s results."""
        return self.velocity_a - self.velocity_b

    @property
    def tangential_velocity_after(self) -> float:
        """u' = v_a,y - v_b,y after the run (m/s, lab y)."""
        return self.velocity_y_a - self.velocity_y_b


@dataclass(frozen=True)
class CollisionSetup:
    """Everything an adapter needs to write its input, computed once from demdt's inputs.

    Positions/velocities follow demdt's kernel exactly; ``stiffness`` is the K (N/m) actually used
    by a law that takes one (:attr:`demdt.laws.LinearLaw.takes_stiffness`: given, or LIGGGHTS' rule
    from the characteristic velocity), None for Hertz; ``damping`` is that law's dashpot
    C = 2 zeta sqrt(m* K) (N s/m, :func:`demdt.laws.linear.damping_coefficient`), nan for Hertz.

    Oblique (``friction`` not None): ``tangential_velocity`` u = v_a,y - v_b,y (m/s) split into
    ``vy_a``, ``vy_b`` like the normal velocity; ``spin_a``, ``spin_b`` (rad/s about +z);
    ``tangential_damping`` (LIGGGHTS ``tangential_damping``; LAMMPS x_gamma,t = 1 or 0);
    ``tangential_stiffness_ratio`` k_t/K of the linear law (None: the engine's default, see the
    adapters). ``friction`` None is the head-on run of before (tangential force zero).
    """

    pair: Pair
    law: str
    velocity: float
    dt: float
    stiffness: float | None
    stiffness_given: bool
    characteristic_velocity: float
    no_tension: bool
    initial_gap: float
    steps: int
    steps_given: bool
    x_a: float
    x_b: float
    v_a: float
    v_b: float
    damping_ratio: float
    damping: float
    friction: float | None = None
    tangential_velocity: float = 0.0
    vy_a: float = 0.0
    vy_b: float = 0.0
    spin_a: float = 0.0
    spin_b: float = 0.0
    tangential_damping: bool = True
    tangential_stiffness_ratio: float | None = None

    @property
    def is_wall(self) -> bool:
        return self.pair.is_wall

    @property
    def uses_characteristic_velocity(self) -> bool:
        """True when the engine forms the stiffness by LIGGGHTS' hooke rule at ``characteristic_velocity``
        (a law that takes a stiffness, none given)."""
        return get_law(self.law).takes_stiffness and not self.stiffness_given

    @property
    def oblique(self) -> bool:
        """True when the engine runs its tangential model (``friction`` given)."""
        return self.friction is not None

    def set_keywords(self, body: str, spin_keyword: str) -> str:
        """The ``set atom`` keywords that give sphere ``body`` ("a" or "b") its tangential
        velocity and its spin about z (``spin_keyword``: ``omegaz`` in LIGGGHTS 3.8, which has
        no ``omega x y z``; ``omega 0.0 0.0`` in LAMMPS); nothing head-on."""
        if not self.oblique:
            return ""
        vy, spin = (self.vy_a, self.spin_a) if body == "a" else (self.vy_b, self.spin_b)
        return f" vy {g17(vy)} {spin_keyword} {g17(spin)}"

    def contact_counter(self, fix_id: str = "demdt_contact") -> list[str]:
        """Input lines (the same in LIGGGHTS and LAMMPS) that count the steps ending with overlap > 0:
        an equal-style overlap variable of the atoms' positions (the 2-D distance; a wall at x_b),
        averaged by ``fix ave/time 1 N N`` over the run of N steps; ``f_<fix_id>`` x N is the count."""
        ra = g17(self.pair.radius_a)
        if self.is_wall:
            overlap = f"{ra}-({g17(self.x_b)}-x[1])"
        else:
            overlap = f"{g17(self.pair.radius_a + self.pair.radius_b)}-sqrt((x[2]-x[1])^2+(y[2]-y[1])^2)"
        return [f"variable demdt_overlap equal {overlap}",
                "variable demdt_touch equal v_demdt_overlap>0",
                f"fix {fix_id} all ave/time 1 {self.steps} {self.steps} v_demdt_touch"]

    def with_steps(self, steps: int) -> "CollisionSetup":
        return replace(self, steps=int(steps))

    def overlap(self, x_a: float, x_b: float, dy: float = 0.0) -> float:
        """Overlap (m) at final positions, the way the engines compute it (``dy`` = y_b - y_a)."""
        if self.is_wall:
            return self.pair.radius_a - (self.x_b - x_a)
        return (self.pair.radius_a + self.pair.radius_b) - math.hypot(x_b - x_a, dy)


def estimate_contact_time(pair: Pair, law: str, velocity: float, stiffness: float | None) -> float:
    """Rough duration of the (damped) contact (s), only to size the number of steps: the law's undamped
    duration (:meth:`~demdt.laws.LinearLaw.undamped_contact_time`) over sqrt(1 - zeta^2)."""
    z = damping_ratio_from_restitution(pair.restitution)
    damp_factor = 1.0 / math.sqrt(max(1.0 - z * z, 0.05))
    return get_law(law).undamped_contact_time(pair, velocity, stiffness) * damp_factor


def make_setup(pair: Pair, law: str, velocity: float, dt: float, *, stiffness: float | None = None,
               characteristic_velocity: float | None = None, no_tension: bool = False,
               initial_gap: float = 0.0, steps: int | None = None, friction: float | None = None,
               tangential_velocity: float = 0.0, spin_a: float = 0.0, spin_b: float = 0.0,
               tangential_damping: bool = True,
               tangential_stiffness_ratio: float | None = None) -> CollisionSetup:
    """Validate the inputs of :meth:`Engine.run_collision` and lay out the collision.

    ``characteristic_velocity`` defaults to ``velocity`` (used by LIGGGHTS' hooke rule when no
    ``stiffness`` is given; ignored for Hertz). ``friction`` mu >= 0 makes the run oblique (the
    tangential and spin arguments need it; see :class:`CollisionSetup`).
    """
    if not isinstance(pair, Pair):
        raise DemdtInputError("pair", pair, "expected a demdt.Pair")
    lawobj = get_law(law)
    law = lawobj.name
    v = check_real("velocity", velocity, low=0.0)
    dt = check_real("dt", dt, low=0.0)
    gap = check_real("initial_gap", initial_gap, low=0.0, low_open=False)
    e = pair.restitution
    if not 0.0 < e <= 1.0:
        raise DemdtInputError("restitution", e, "must lie in (0, 1] for an engine run")
    vc = v if characteristic_velocity is None else check_real("characteristic_velocity",
                                                              characteristic_velocity, low=0.0)
    given = stiffness is not None
    if given and not lawobj.takes_stiffness:
        raise DemdtInputError("stiffness", stiffness, "only the linear law takes a stiffness")
    # the K and C = 2 zeta sqrt(m* K) of a law that takes a stiffness (given, or LIGGGHTS' rule at vc)
    normal = lawobj.constants(pair, no_tension=bool(no_tension), stiffness=stiffness,
                              characteristic_velocity=vc) if lawobj.takes_stiffness else None
    k = None if normal is None else normal.stiffness
    if steps is not None:
        if isinstance(steps, bool) or int(steps) != steps or steps < 1:
            raise DemdtInputError("steps", steps, "expected a positive integer")
        n = int(steps)
    else:
        t_est = gap / v + 2.0 * estimate_contact_time(pair, law, v, k)
        n = int(math.ceil(t_est / dt)) + 10
    obl = _oblique_inputs(pair, law, friction, tangential_velocity, spin_a, spin_b, tangential_damping,
                          tangential_stiffness_ratio)
    if n > 50_000_000:
        raise DemdtInputError("dt", dt, f"needs about {n} steps to finish the collision; use a larger dt")
    va, vb = pair.split_velocity(v)
    if pair.is_wall:
        xb = pair.radius_a + gap
    else:
        xb = pair.radius_a + pair.radius_b + gap
    z = damping_ratio_from_restitution(e)
    c = math.nan if normal is None else normal.damping
    return CollisionSetup(pair=pair, law=law, velocity=v, dt=dt, stiffness=k, stiffness_given=given,
                          characteristic_velocity=vc, no_tension=bool(no_tension), initial_gap=gap,
                          steps=n, steps_given=steps is not None, x_a=0.0, x_b=xb, v_a=va, v_b=vb,
                          damping_ratio=z, damping=c, **obl)


def _oblique_inputs(pair: Pair, law: str, friction, u, spin_a, spin_b, damping_on, ratio) -> dict:
    """The oblique fields of :class:`CollisionSetup`, checked (empty dict head-on)."""
    u = check_real("tangential_velocity", u)
    wa, wb = check_real("spin_a", spin_a), check_real("spin_b", spin_b)
    if friction is None:
        for name, value in (("tangential_velocity", u), ("spin_a", wa), ("spin_b", wb)):
            if value != 0.0:
                raise DemdtInputError(name, value, "an oblique run needs friction (mu >= 0)")
        if ratio is not None:
            raise DemdtInputError("tangential_stiffness_ratio", ratio, "an oblique run needs friction (mu >= 0)")
        return {}
    mu = check_real("friction", friction, low=0.0, low_open=False)
    if pair.is_wall and wb != 0.0:
        raise DemdtInputError("spin_b", spin_b, "must be 0 for a sphere-wall pair: walls do not rotate")
    if ratio is not None:
        if get_law(law).tangential_stiffness_ratio is None:
            raise DemdtInputError("tangential_stiffness_ratio", ratio,
                                  "applies to the linear law; Mindlin uses k_t = 8 G* sqrt(R* delta)")
        ratio = check_real("tangential_stiffness_ratio", ratio, low=0.0)
    vya, vyb = pair.split_velocity(u)
    return dict(friction=mu, tangential_velocity=u, vy_a=vya, vy_b=vyb, spin_a=wa, spin_b=wb,
                tangential_damping=bool(damping_on), tangential_stiffness_ratio=ratio)


def g17(x: float) -> str:
    """A float written so that the engine reads back the identical double."""
    return repr(float(x))


@dataclass(frozen=True)
class RawRun:
    """What an engine run returns before interpretation: final state or an error."""

    x_a: float = math.nan
    x_b: float = math.nan
    v_a: float = math.nan
    v_b: float = math.nan
    y_a: float = 0.0
    y_b: float = 0.0
    vy_a: float = 0.0
    vy_b: float = 0.0
    spin_a: float = 0.0
    spin_b: float = 0.0
    contact_steps: int = -1
    wall_time_s: float = math.nan
    loop_time_s: float = math.nan
    error: str = ""
    timed_out: bool = False


class Engine(ABC):
    """A real DEM engine driven through its input language.

    A concrete adapter declares ``name``, ``install_hint`` and ``traits`` (:class:`EngineTraits`);
    the base declares none, and a subclass without them is refused when it is defined, so no
    adapter runs on defaults it did not state.
    """

    name: str = ""
    install_hint: str = ""
    traits: EngineTraits

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if not isinstance(getattr(cls, "traits", None), EngineTraits):
            raise TypeError(f"engine adapter {cls.__name__} must declare traits = EngineTraits(...)")

    # -- to implement -----------------------------------------------------------------
    @abstractmethod
    def is_installed(self) -> bool:
        """True when the engine can be run on this machine."""

    @abstractmethod
    def version(self) -> str | None:
        """The engine's version string, or None when not installed."""

    @abstractmethod
    def script(self, setup: CollisionSetup) -> str:
        """The engine's input script for one collision."""

    @abstractmethod
    def _run_scripts(self, setups: list[CollisionSetup], timeout: float) -> list[RawRun]:
        """Run the engine on each setup; one RawRun per setup."""

    def check_setup(self, setup: CollisionSetup) -> None:
        """Raise DemdtInputError for inputs the engine would reject; adapters add their own limits."""
        check_choice("law", setup.law, self.traits.laws)

    def tangential_stiffness_ratio(self, setup: CollisionSetup) -> float | None:
        """k_t/K the engine applies in the linear law of an oblique ``setup`` (None for Hertz or
        head-on): the requested ratio, default the law's (:attr:`demdt.laws.LinearLaw.tangential_stiffness_ratio`,
        2/7); adapters whose engine rounds it override."""
        default = get_law(setup.law).tangential_stiffness_ratio
        if not setup.oblique or default is None:
            return None
        ratio = setup.tangential_stiffness_ratio
        return default if ratio is None else ratio

    def wall_touching(self, pair: Pair, law: str) -> TouchingContact | None:
        """The touching quirk (:class:`TouchingContact`) where it applies to this pair and law, else None."""
        quirk = self.traits.wall_touching
        if quirk is not None and pair.is_wall and get_law(law).name in quirk.laws:
            return quirk
        return None

    # -- shared -------------------------------------------------------------------------
    def run_collision(self, pair: Pair, law: str, velocity: float, dt: float, *,
                      stiffness: float | None = None, characteristic_velocity: float | None = None,
                      no_tension: bool = False, initial_gap: float = 0.0, steps: int | None = None,
                      timeout: float = 120, **oblique) -> EngineResult:
        """Simulate one collision in the engine; see the module docstring. ``oblique``: the
        keywords ``friction``, ``tangential_velocity``, ``spin_a``, ``spin_b``,
        ``tangential_damping``, ``tangential_stiffness_ratio`` of :func:`make_setup`."""
        setup = make_setup(pair, law, velocity, dt, stiffness=stiffness,
                           characteristic_velocity=characteristic_velocity, no_tension=no_tension,
                           initial_gap=initial_gap, steps=steps, **oblique)
        return self.run_setups([setup], timeout=timeout)[0]

    def run_setups(self, setups: list[CollisionSetup], timeout: float = 120,
                   max_retries: int = 3) -> list[EngineResult]:
        """Run several prepared collisions (one engine process where the adapter can batch).

        A run whose contact had not ended is rerun with twice the steps (up to ``max_retries``
        times) unless the caller fixed ``steps``.
        """
        timeout = check_real("timeout", timeout, low=0.0)
        for s in setups:
            self.check_setup(s)
        if not self.is_installed():
            return [self._result(s, RawRun(error=self.install_hint), STATUS_NOT_INSTALLED) for s in setups]
        results: list[EngineResult | None] = [None] * len(setups)
        todo = list(range(len(setups)))
        current = list(setups)
        deadline = time.monotonic() + timeout
        for attempt in range(max_retries + 1):
            left = deadline - time.monotonic()
            if left <= 0:
                for i in todo:
                    results[i] = self._result(current[i], RawRun(timed_out=True), STATUS_TIMEOUT)
                break
            raws = self._run_scripts([current[i] for i in todo], left)
            again = []
            for i, raw in zip(todo, raws):
                res = self._interpret(current[i], raw)
                results[i] = res
                if res.status == STATUS_NOT_SEPARATED and not current[i].steps_given and attempt < max_retries:
                    current[i] = current[i].with_steps(2 * current[i].steps)
                    again.append(i)
            todo = again
            if not todo:
                break
        return results  # type: ignore[return-value]

    def _interpret(self, setup: CollisionSetup, raw: RawRun) -> EngineResult:
        if raw.timed_out:
            return self._result(setup, raw, STATUS_TIMEOUT)
        if raw.error:
            return self._result(setup, raw, STATUS_ENGINE_ERROR)
        overlap = setup.overlap(raw.x_a, raw.x_b, raw.y_b - raw.y_a)
        if setup.is_wall:
            separating = raw.v_a < 0.0
        else:  # the distance grows: (x_b - x_a)(v_b - v_a) + (y_b - y_a)(vy_b - vy_a) > 0
            separating = ((raw.x_b - raw.x_a) * (raw.v_b - raw.v_a)
                          + (raw.y_b - raw.y_a) * (raw.vy_b - raw.vy_a)) > 0.0
        if not (overlap < 0.0 and separating):
            return self._result(setup, raw, STATUS_NOT_SEPARATED)
        return self._result(setup, raw, STATUS_OK)

    def _result(self, setup: CollisionSetup, raw: RawRun, status: str) -> EngineResult:
        vb = 0.0 if setup.is_wall else raw.v_b
        e = (vb - raw.v_a) / (setup.v_a - setup.v_b) if status == STATUS_OK else math.nan
        msg = {
            STATUS_OK: "",
            STATUS_NOT_SEPARATED: f"contact had not ended after {setup.steps} steps",
            STATUS_TIMEOUT: "engine run timed out",
            STATUS_NOT_INSTALLED: f"{self.name} is not installed: {self.install_hint}",
            STATUS_ENGINE_ERROR: raw.error,
        }[status]
        overlap = setup.overlap(raw.x_a, raw.x_b, raw.y_b - raw.y_a) if math.isfinite(raw.x_a) else math.nan
        wall = setup.is_wall
        return EngineResult(restitution=e, velocity_a=raw.v_a, velocity_b=vb, wall_time_s=raw.wall_time_s,
                            steps=setup.steps, status=status, message=msg, loop_time_s=raw.loop_time_s,
                            final_overlap=overlap, engine=self.name, script=self.script(setup),
                            velocity_y_a=raw.vy_a, velocity_y_b=0.0 if wall else raw.vy_b,
                            spin_a=raw.spin_a, spin_b=0.0 if wall else raw.spin_b,
                            contact_steps=raw.contact_steps)

