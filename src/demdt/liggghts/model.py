"""What the LIGGGHTS script reader returns: the result types, all in SI units.

:class:`ScriptSetup` is the whole script; its :attr:`ScriptSetup.runs` holds one
:class:`RunState` per executed ``run`` command (the materials, contact law, particle classes,
walls and time step active during that run), and :attr:`ScriptSetup.findings` the
:class:`Finding` records ``demdt check`` must report (features that change sizes or stiffness
and are not accounted for, particles of unknown size, what LIGGGHTS itself refuses, speeds).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

from ..errors import DemdtInputError
from ..model.materials import Material

# kinds of Finding (the vocabulary check reads)
UNSUPPORTED = "unsupported"
UNKNOWN_PARTICLES = "unknown-particles"
LIGGGHTS_REFUSES = "liggghts-refuses"
SPEED = "speed"
FINDING_KINDS = (UNSUPPORTED, UNKNOWN_PARTICLES, LIGGGHTS_REFUSES, SPEED)


@dataclass(frozen=True)
class Location:
    """Where a command was read: the file and the 1-based line it starts on."""

    path: Path
    line: int

    def __str__(self) -> str:
        return f"{self.path.name}:{self.line}"


class ScriptError(DemdtInputError):
    """A malformed or unsupported input script. ``str(err)`` is ``"path:line: message"``, or
    ``"path: message"`` for a problem of the whole file (``line`` 0)."""

    def __init__(self, path: Any, line: int, message: str, value: Any = None):
        self.path = Path(path) if path is not None else None
        self.line = int(line)
        self.message = message
        where = f"{path}:{line}" if self.line > 0 else f"{path}"
        # keep DemdtInputError's attributes meaningful for code that reads them
        self.parameter = where
        self.value = value
        self.allowed = message
        ValueError.__init__(self, f"{where}: {message}")

    def __reduce__(self):
        return (ScriptError, (self.path, self.line, self.message, self.value))


class ParticleClass(NamedTuple):
    """One kind of particle the script creates or inserts.

    ``radius`` (m) is the SMALLEST radius the source can produce (a ``uniform min max``
    template gives ``min``, ``gaussian mu sigma`` gives ``mu - 3 sigma`` where LIGGGHTS
    truncates it, a superquadric ``shape a b c`` its smallest semi-axis); ``density``
    (kg/m^3) likewise the smallest. ``origin`` says where the class comes from ("template",
    "create_atoms", "set", "pour", "user"); ``size_note`` says how a size range was reduced to
    one radius. Whether a class moves is a property of each run (:meth:`RunState.moves`).
    """

    atom_type: int
    radius: float
    density: float
    source_line: Location
    origin: str = ""
    size_note: str = ""

    @property
    def label(self) -> str:
        return f"type {self.atom_type} R={self.radius:g} m rho={self.density:g} kg/m^3"


class GivenStiffness(NamedTuple):
    """``model hooke/stiffness``: the normal force is F = kn delta + c delta_dot per type pair
    (LIGGGHTS normal_model_hooke_stiffness.h), kn from ``property/global kn`` (N/m) and c =
    gamman_abs (N s/m, ``absolute_damping on``) or m* gamman (gamman in 1/s). Matrices are
    indexed ``[type_a - 1][type_b - 1]``."""

    kn: tuple
    gamman: tuple
    absolute: bool

    def stiffness(self, type_a: int, type_b: int) -> float:
        """kn between the two types, N/m."""
        return self.kn[type_a - 1][type_b - 1]

    def damping(self, type_a: int, type_b: int, effective_mass: float) -> float:
        """The normal damping coefficient c, N s/m, for a pair of effective mass ``effective_mass`` (kg)."""
        g = self.gamman[type_a - 1][type_b - 1]
        return g if self.absolute else effective_mass * g


class Tangential(NamedTuple):
    """The tangential model of a contact as LIGGGHTS 3.8 runs it.

    ``model``: ``off`` (no tangential force: LIGGGHTS 3.8's default when the pair style or wall
    names none; it then runs without coefficientFriction), ``no_history`` (a Coulomb-capped dashpot
    F_t = -min(mu |F_n|, gamma_t |v_t|) v_t/|v_t|, no spring: src/tangential_model_no_history.h) or
    ``history`` (the spring with history and the Coulomb cap: src/tangential_model_history.h).
    ``damping``: the normal model's ``tangential_damping`` (default on). ``kt_to_kn_user``: hooke's
    ``ktToKnUser`` (on: k_t = 2/7 k_n; off, the default: k_t = k_n; src/normal_model_hooke.h).
    """

    model: str = "off"
    damping: bool = True
    kt_to_kn_user: bool = False


class WallSpec(NamedTuple):
    """A wall particles can hit: its material type, its kind, where it is defined, its own law.

    ``kind`` is the primitive (``"xplane"``, ``"zcylinder"``, ...) or ``"mesh:<file>"``.
    ``model`` is this wall's contact law ("hertz-mindlin" | "linear", or "hertz/stiffness",
    which demdt cannot check): the one its ``fix
    wall/gran`` names, or the pair style's when it names none. ``limit_force`` is the wall's
    own ``limitForce`` (LIGGGHTS: each contact model instance reads its own keyword and
    defaults to off, so a wall without ``limitForce on`` does not limit the force even if
    the pair style does).
    """

    atom_type: int
    kind: str
    source_line: Location
    model: str = "hertz-mindlin"
    limit_force: bool = False
    fix_id: str = ""
    stiffness: GivenStiffness | None = None     # model hooke/stiffness: its kn and damping
    tangential: Tangential = Tangential()       # this wall's own tangential model


class TimestepCheck(NamedTuple):
    """The script's own ``fix check/timestep/gran nevery fraction_r fraction_h [vmax v]``."""

    fraction_rayleigh: float
    fraction_hertz: float
    vmax: float                 # SI; 0 when not given (LIGGGHTS' default)
    source_line: Location


class Finding(NamedTuple):
    """Something ``demdt check`` must report; ``kind`` is one of :data:`FINDING_KINDS`.

    "unsupported": changes sizes or stiffness and is not accounted for (check ends non-OK);
    "unknown-particles": particles of unknown size (read_restart, read_data);
    "liggghts-refuses": LIGGGHTS 3.8 itself refuses this (a warning next to the verdict);
    "speed": a speed the script states, ``value_m_s`` (m/s).
    """

    location: Location
    kind: str
    message: str
    value_m_s: float | None = None
    atom_type: int | None = None


@dataclass(frozen=True)
class RunState:
    """The script's state during one executed ``run`` (or at the end of a script without one).

    ``materials[t]`` is the :class:`~demdt.Material` of atom type ``t`` (E, nu from the
    per-type vectors, restitution and friction from the diagonals of the coefficientRestitution
    and coefficientFriction matrices (the materials' default mu without one);
    density of the type's first particle class, 1 kg/m^3 for a type only walls use).
    ``restitution_matrix[i-1][j-1]`` is e between types i, j, ``friction_matrix[i-1][j-1]``
    mu (coefficientFriction; empty when the script gives none). ``particle_classes`` holds the
    classes that exist or can be inserted during this run (cumulative: particles inserted
    by an earlier run are still there); ``walls`` the walls active during this run.
    ``integrated`` is False when no integrator (``fix nve/sphere`` or another ``nve*``) is
    active during this run: nothing moves, so no collision happens in it. ``immobile`` holds
    the classes no active integrator moves (in no integrated group, or held by ``fix
    freeze``): a base layer. Mobility is per run: a class can move in one run and not in
    another. ``tangential`` is the pair style's :class:`Tangential` model (each wall has its own).
    """

    location: Location
    context: str
    timestep_s: float
    model: str                                  # pair style law: "hertz-mindlin" | "linear" | "hertz/stiffness"
    limit_force: bool                           # the pair style's limitForce
    characteristic_velocity: float | None       # m/s
    materials: dict
    restitution_matrix: tuple
    particle_classes: tuple
    walls: tuple
    integrated: bool = True
    immobile: frozenset = frozenset()
    stiffness: GivenStiffness | None = None     # the pair style is model hooke/stiffness
    friction_matrix: tuple = ()                 # coefficientFriction; () when the script gives none
    tangential: Tangential = Tangential()       # the pair style's tangential model

    def restitution(self, type_a: int, type_b: int) -> float:
        """Coefficient of restitution LIGGGHTS uses between atom types ``type_a`` and ``type_b``."""
        return self.restitution_matrix[type_a - 1][type_b - 1]

    def friction(self, type_a: int, type_b: int) -> float | None:
        """Coulomb friction coefficient mu LIGGGHTS uses between atom types ``type_a`` and
        ``type_b`` (coefficientFriction); None when the script gives none (the materials' default)."""
        if not self.friction_matrix:
            return None
        return self.friction_matrix[type_a - 1][type_b - 1]

    def material_for(self, particle: ParticleClass) -> Material:
        """The material of one particle class: its type's E, nu, e with the class's density."""
        return replace(self.materials[particle.atom_type], density=particle.density)

    def moves(self, particle: ParticleClass) -> bool:
        """Whether an integrator moves ``particle``'s class during this run."""
        return self.integrated and particle not in self.immobile

    def contacts_key(self) -> tuple:
        """What decides the contacts and the step: equal keys, same check (location aside)."""
        return (self.timestep_s, self.model, self.limit_force, self.characteristic_velocity, self.stiffness,
                tuple(sorted(self.materials.items())), self.restitution_matrix, self.friction_matrix,
                _classes_key(self.particle_classes, self), _walls_key(self.walls), self.tangential)


def _classes_key(classes, run) -> tuple:
    return tuple((c.atom_type, c.radius, c.density, run.moves(c)) for c in classes)


def _walls_key(walls) -> tuple:
    return tuple((w.atom_type, w.kind, w.model, w.limit_force, w.stiffness, w.tangential) for w in walls)


@dataclass(frozen=True)
class ScriptSetup:
    """What a LIGGGHTS script says about its collisions, in SI units.

    ``runs`` is one :class:`RunState` per executed ``run`` whose contacts differ from every
    earlier one (a loop that repeats an identical run is stored once); a script without
    ``run`` gives one state for its end, with a note. ``findings`` are the
    :class:`Finding` records. The other fields are derived from ``runs`` for callers that
    want one answer: ``timestep_s`` is the largest step of any run; ``model``,
    ``limit_force``, ``characteristic_velocity``, ``materials`` and
    ``restitution_matrix`` are those of the last run; ``particle_classes`` and ``walls`` the
    union over all runs.
    """

    path: Path
    timestep_s: float
    units: str
    atom_style: str | None
    model: str                                  # "hertz-mindlin" | "linear"
    limit_force: bool
    characteristic_velocity: float | None
    materials: dict
    restitution_matrix: tuple
    particle_classes: tuple
    walls: tuple
    notes: tuple
    source_files: tuple
    n_atom_types: int | None = None
    integrator: str = "velocity-verlet"
    timestep_check: TimestepCheck | None = None
    timestep_source: Location | None = None
    runs: tuple = ()
    findings: tuple = ()

    def restitution(self, type_a: int, type_b: int) -> float:
        """Coefficient of restitution LIGGGHTS uses between atom types ``type_a`` and ``type_b``."""
        return self.restitution_matrix[type_a - 1][type_b - 1]

    def material_for(self, particle: ParticleClass) -> Material:
        """The material of one particle class: its type's E, nu, e with the class's density."""
        return replace(self.materials[particle.atom_type], density=particle.density)

    @property
    def wall_types(self) -> tuple:
        """Distinct wall material types, in order of appearance."""
        return tuple(dict.fromkeys(w.atom_type for w in self.walls))
