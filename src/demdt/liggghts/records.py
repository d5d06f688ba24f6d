"""The reader's internal records of what the script defined (not part of the result) and the
vocabulary of LIGGGHTS granular models the reader understands."""

from __future__ import annotations

from dataclasses import dataclass

from .model import Location


@dataclass
class Property:
    """A fix property/global: ``values`` row by row, ``ncols`` columns (1 for a vector)."""

    fix_id: str
    name: str
    style: str
    values: list
    ncols: int
    loc: Location


@dataclass
class Template:
    """A fix particletemplate/sphere."""

    atom_type: int
    radius: float               # the smallest the template can produce
    density: float              # the smallest
    loc: Location
    size_note: str = ""


@dataclass
class Population:
    """Atoms made by create_atoms (or read by read_data and given sizes by set)."""

    atom_type: int
    radius: float | None        # None: LIGGGHTS' default (diameter 1)
    density: float | None       # None: LIGGGHTS' default (density 1)
    loc: Location
    ids: range | None           # atom IDs when known (create_atoms single/random)
    mass: float | None = None
    origin: str = "create_atoms"
    size_note: str = ""


@dataclass
class Wall:
    """One wall of a fix wall/gran; ``model``/``limit_force`` None when the fix names none."""

    atom_type: int
    kind: str
    loc: Location
    fix_id: str
    model: str | None
    limit_force: bool | None
    stiffness: str | None = None    # model hooke/stiffness: its damping, see Pair
    tangential: str | None = None   # the tangential model the fix names (None: none named)
    tangential_damping: bool = True     # tangential_damping on|off
    kt_to_kn_user: bool = False         # hooke: ktToKnUser on|off


@dataclass
class Pair:
    """The pair style: its law and its limitForce. ``stiffness`` is None for the material-based
    models; for ``model hooke/stiffness`` its damping: "absolute" (``absolute_damping on``,
    gamman_abs) or "mass" (m* gamman)."""

    model: str
    limit_force: bool
    loc: Location
    style: str
    stiffness: str | None = None
    tangential: str | None = None   # the tangential model named (None: LIGGGHTS' default)
    tangential_damping: bool = True     # tangential_damping on|off
    kt_to_kn_user: bool = False         # hooke: ktToKnUser on|off


@dataclass
class Inserter:
    """A fix that inserts particles (insert/*, pour): the distributions it draws from."""

    style: str
    group: str
    distributions: list         # particledistribution fix IDs
    classes: list               # (type, radius, density, loc, origin, size_note, group) read directly
    loc: Location


PRIMITIVES = {"xplane": 1, "yplane": 1, "zplane": 1, "xcylinder": 3, "ycylinder": 3, "zcylinder": 3}
GRAN_MODEL_TYPES = ("model", "tangential", "cohesion", "rolling_friction", "surface")
MODELS = {"hertz": "hertz-mindlin", "hooke": "linear"}
LINEAR_STIFFNESS_MODEL = "hooke/stiffness"     # the linear law with per-type-pair kn and damping given
HERTZ_STIFFNESS_MODEL = "hertz/stiffness"      # its damping grows as sqrt(overlap): no demdt law
OLD_PAIR_STYLES = {
    "gran/hertz/history": "hertz", "gran/hertz/history/simple": "hertz",
    "gran/hooke/history": "hooke", "gran/hooke": "hooke", "gran/hooke/history/simple": "hooke",
}
ON_OFF = ("on", "off")
SET_KEYWORD_NARGS = {
    "type": 1, "type/fraction": 3, "mol": 1, "x": 1, "y": 1, "z": 1, "vx": 1, "vy": 1, "vz": 1,
    "omegax": 1, "omegay": 1, "omegaz": 1, "inertiax": 1, "inertiay": 1, "inertiaz": 1,
    "charge": 1, "quat": 4, "quat/random": 1, "quat_direct": 4, "diameter": 1, "shape": 3,
    "length": 1, "tri": 1, "theta": 1, "angmom": 3, "mass": 1, "density": 1, "volume": 1,
    "image": 3, "bond": 1, "add": 1, "until": 1, "blockiness": 2, "aspect_ratio": 2,
    "dipole": 3, "dipole/random": 2,
}

# What cannot change a size, a stiffness, a speed or the step (output, parallel layout,
# neighbour lists, bookkeeping): skipped silently and named once in a summary note. Any other
# command or fix style demdt does not read gets a note of its own line.
INERT_COMMANDS = frozenset({
    "atom_modify", "boundary", "newton", "communicate", "comm_modify", "neighbor", "neigh_modify",
    "processors", "partition", "package", "suffix", "echo", "log", "print", "info",
    "thermo", "thermo_style", "thermo_modify", "dump", "dump_modify", "undump", "write_dump",
    "write_data", "write_restart", "restart", "compute", "compute_modify", "uncompute", "output",
    "lattice", "pair_coeff",
})
INERT_FIX_STYLES = frozenset({
    "print", "gravity", "store/force", "store/state", "contacthistory", "contacthistory/mesh",
    "neighlist/mesh", "massflow/mesh", "massflow/mesh/sieve", "property/atom",
    "property/atom/timetracer", "property/atom/regiontracer/time", "property/atom/tracer",
    "property/atom/tracer/stream", "heat/gran", "heat/gran/conduction",
})
INERT_FIX_PREFIXES = ("ave/",)
INERT_PROPERTIES = frozenset({
    "coefficientRollingFriction", "coefficientRollingViscousDamping",
    "cohesionEnergyDensity", "thermalConductivity", "thermalCapacity",
    "kt", "gammat", "gammat_abs",               # hooke/stiffness: tangential only
})
