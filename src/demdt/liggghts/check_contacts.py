"""The contact set of a LIGGGHTS script: every binary contact any of its runs can produce.

For each :class:`~demdt.liggghts.RunState` (the script's state during one executed ``run``)
the contacts are those of its :class:`~demdt.model.contactset.ContactSet` (the run's particle
classes and active walls with that state's materials, restitution and friction, the one
enumeration of pairs every front end uses). What is the script's own is added here: every
contact's law options (a wall can have its own model and ``limitForce``) and mobility. Two
bodies that no integrator moves during a run do not collide in it (:meth:`RunState.moves`, per
run): a pair of immobile classes (a frozen base layer with itself) and an immobile class against
a wall are left out; immobile x mobile is kept; a run with no integrator active contributes no
contact.

Identical contacts (same pair constants, friction included, and law options) are merged across
classes and runs; each unique contact is checked at the largest timestep of the runs in which it
is active.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..laws import LAWS, get_law, law_takes_stiffness
from ..model.contactset import ContactSet, ParticleClass, Wall
from ..model.pair import Pair

__all__ = ["ContactLaw", "Occurrence", "ScriptContact", "script_contacts"]

LIGGGHTS_KT_TO_KN = 0.285714286
"""hooke's k_t/k_n with ``ktToKnUser on``: the literal of LIGGGHTS' src/normal_model_hooke.h (2/7 to 9 digits)."""


@dataclass(frozen=True)
class ContactLaw:
    """The law options of one contact as LIGGGHTS runs it (``nve/sphere``: velocity Verlet).

    characteristic_velocity : m/s, the linear law's (``hooke``) stiffness speed; None for Hertz.
    stiffness : N/m, the linear law's given K (``hooke/stiffness``: kn of the type pair), else None.
    tangential : the LIGGGHTS tangential model (:class:`~demdt.liggghts.model.Tangential` ``model``):
        ``off`` (none named: no tangential force), ``no_history`` or ``history``.
    tangential_damping : ``tangential_damping on`` (LIGGGHTS' default).
    tangential_stiffness_ratio : the linear law's k_t/k_n as LIGGGHTS runs it (``hooke``: 1, or 2/7
        with ``ktToKnUser on``; src/normal_model_hooke.h); None for Hertz (Mindlin, 8 G* sqrt(R* delta)).
    """

    law: str                                # "hertz-mindlin" | "linear"
    no_tension: bool                        # limitForce on
    characteristic_velocity: float | None
    integrator: str = "velocity-verlet"
    stiffness: float | None = None
    tangential: str = "off"
    tangential_damping: bool = True
    tangential_stiffness_ratio: float | None = None

    @property
    def has_tangential_spring(self) -> bool:
        """Whether the script runs the tangential spring with history that demdt's kernel runs
        (``tangential history``); ``off`` has no tangential force, ``no_history`` a capped dashpot."""
        return self.tangential == "history"

    def kwargs(self) -> dict:
        """Keyword arguments of :func:`demdt.collide` / :func:`demdt.recommend` for this law (the
        tangential ones as LIGGGHTS runs them: ``tangential_engine`` liggghts is the default)."""
        return dict(law=self.law, no_tension=self.no_tension, characteristic_velocity=self.characteristic_velocity,
                    integrator=self.integrator, damping="formula", stiffness=self.stiffness,
                    tangential_damping=self.tangential_damping,
                    tangential_stiffness_ratio=self.tangential_stiffness_ratio)


@dataclass(frozen=True)
class Occurrence:
    """Where one unique contact occurs: a run, a class and a second class or a wall (indices)."""

    run: int                                # index into the script's runs
    class_a: int                            # index into the unique particle classes
    class_b: int | None                     # None for a wall contact
    wall: int | None                        # index into the unique walls


@dataclass(frozen=True)
class ScriptContact:
    """One unique contact of the script: its pair constants, its law and its (largest) step."""

    pair: Pair
    law: ContactLaw
    timestep_s: float                       # the largest step of the runs in which it is active
    occurrences: tuple                      # Occurrence, first one first

    @property
    def kind(self) -> str:
        return "sphere-wall" if self.pair.is_wall else "sphere-sphere"

    @property
    def runs(self) -> tuple:
        """Indices of the runs in which this contact is active, in order."""
        return tuple(dict.fromkeys(o.run for o in self.occurrences))


def _material_key(m) -> tuple:
    return (m.density, m.youngs_modulus, m.poisson_ratio)


def _sphere_key(material, radius) -> tuple:
    return (radius,) + _material_key(material)


def _given(pair: Pair, law: ContactLaw, given, type_a: int, type_b: int, what: str, problems: list):
    """``model hooke/stiffness``: the pair with the restitution its damping gives and the law with
    its kn (exact: demdt's linear law with K = kn and zeta from e by eq 10 has C = 2 zeta sqrt(m* K),
    the script's c); (None, None) when the contact is overdamped, which no demdt law reproduces."""
    from ..laws._damping import restitution_from_damping_ratio_eq10

    k = given.stiffness(type_a, type_b)
    m = pair.effective_mass
    zeta = given.damping(type_a, type_b, m) / (2.0 * math.sqrt(m * k)) if k > 0 else math.inf
    if not 0.0 <= zeta < 1.0:
        problems.append(f"{what}: model hooke/stiffness with kn {k:g} N/m and damping ratio {zeta:.3g} (>= 1: "
                        "overdamped, or kn <= 0): no demdt law reproduces it; not checked")
        return None, None
    return replace(pair, restitution=restitution_from_damping_ratio_eq10(zeta)), replace(law, stiffness=k)


def script_contacts(runs, classes_of=None, problems: list | None = None) -> tuple[tuple, tuple, tuple]:
    """(contacts, classes, walls) of a sequence of run states.

    ``classes_of(k, run)`` (default ``run.particle_classes``) gives the particle classes of run
    ``k``; ``classes`` and ``walls`` are the unique ones over all runs (first appearance first)
    that the :class:`Occurrence` indices refer to. Each run's contacts are those of its
    :class:`~demdt.model.contactset.ContactSet` (its classes and walls, with the run's
    restitution and friction matrices), in that set's order; contacts of a law demdt cannot
    reproduce are left out (``model hertz/stiffness``: a finding of the reader; an overdamped
    ``hooke/stiffness`` contact: a message appended to ``problems``).
    """
    problems = [] if problems is None else problems
    classes: dict = {}
    walls: dict = {}
    found: dict = {}          # key -> [pair, law, dt, [occurrences]]
    for k, run in enumerate(runs):
        run_classes = list(run.particle_classes if classes_of is None else classes_of(k, run))
        idx = [classes.setdefault(c, len(classes)) for c in run_classes]
        w_idx = [walls.setdefault(w, len(walls)) for w in run.walls]
        if not run.materials or not run_classes:    # materials the reader could not give: a finding of its own
            continue
        pair_law = ContactLaw(run.model, bool(run.limit_force), run.characteristic_velocity
                              if law_takes_stiffness(run.model) and run.stiffness is None else None,
                              **_tangential(run.model, run.tangential))
        wall_laws = [ContactLaw(w.model, bool(w.limit_force), run.characteristic_velocity
                                if law_takes_stiffness(w.model) and w.stiffness is None else None,
                                **_tangential(w.model, w.tangential)) for w in run.walls]
        for c in run_contact_set(run, run_classes).contacts:
            ci = run_classes[c.class_a]
            if c.wall is None:
                cj = run_classes[c.class_b]
                if run.model not in LAWS or not (run.moves(ci) or run.moves(cj)):
                    continue
                pair, law, given = _oriented(c.pair), pair_law, run.stiffness
                type_b = cj.atom_type
                what = f"types {ci.atom_type} R={ci.radius:g} m and {cj.atom_type} R={cj.radius:g} m"
                occurrence = Occurrence(k, idx[c.class_a], idx[c.class_b], None)
            else:
                w = run.walls[c.wall]
                if w.model not in LAWS or not run.moves(ci):
                    continue
                pair, law, given = c.pair, wall_laws[c.wall], w.stiffness
                type_b = w.atom_type
                what = f"type {ci.atom_type} R={ci.radius:g} m and wall type {w.atom_type} ({w.kind})"
                occurrence = Occurrence(k, idx[c.class_a], None, w_idx[c.wall])
            if given is not None:
                pair, law = _given(pair, law, given, ci.atom_type, type_b, what, problems)
                if pair is None:
                    continue
            key = (pair.is_wall, _sphere_key(pair.material_a, pair.radius_a),
                   _material_key(pair.material_b) if pair.is_wall else _sphere_key(pair.material_b, pair.radius_b),
                   pair.restitution, pair.friction, law)
            _add(found, key, pair, law, run.timestep_s, occurrence)
    contacts = tuple(ScriptContact(p, law, dt, tuple(occ)) for p, law, dt, occ in found.values())
    return contacts, tuple(classes), tuple(walls)


def _tangential(model: str, tangential) -> dict:
    """The :class:`ContactLaw` tangential fields of a LIGGGHTS normal ``model`` (demdt's law name)
    and its :class:`~demdt.liggghts.model.Tangential`: hooke's k_t = k_n, or 2/7 k_n with
    ``ktToKnUser on`` (LIGGGHTS src/normal_model_hooke.h); Hertz takes Mindlin's from G* and R*."""
    ratio = None
    if model in LAWS and get_law(model).tangential_stiffness_ratio is not None:   # a k_t = ratio k_n law
        ratio = LIGGGHTS_KT_TO_KN if tangential.kt_to_kn_user else 1.0
    return dict(tangential=tangential.model, tangential_damping=bool(tangential.damping),
                tangential_stiffness_ratio=ratio)


def run_contact_set(run, run_classes) -> ContactSet:
    """The :class:`~demdt.model.contactset.ContactSet` of one run: ``run_classes`` (class ``i``
    labelled ``class i``) and the run's walls (``wall w``) with their types' materials and the
    run's restitution and friction matrices."""
    types = {}
    sides = []
    for i, c in enumerate(run_classes):
        types[f"class {i}"] = c.atom_type
        sides.append(ParticleClass(f"class {i}", run.material_for(c), c.radius))
    wall_sides = []
    for w_i, w in enumerate(run.walls):
        types[f"wall {w_i}"] = w.atom_type
        wall_sides.append(Wall(f"wall {w_i}", run.materials[w.atom_type]))
    return ContactSet(sides, wall_sides, restitution=lambda a, b: run.restitution(types[a.label], types[b.label]),
                      friction=lambda a, b: run.friction(types[a.label], types[b.label]))


def _oriented(pair: Pair) -> Pair:
    """A sphere pair with its smaller sphere (radius, then material) as sphere a, so that the
    same two classes give the same pair whichever comes first."""
    if _sphere_key(pair.material_a, pair.radius_a) <= _sphere_key(pair.material_b, pair.radius_b):
        return pair
    return replace(pair, material_a=pair.material_b, radius_a=pair.radius_b,
                   material_b=pair.material_a, radius_b=pair.radius_a)


def _add(found: dict, key, pair: Pair, law: ContactLaw, dt: float, occurrence: Occurrence) -> None:
    entry = found.get(key)
    if entry is None:
        found[key] = [pair, law, dt, [occurrence]]
    else:
        entry[2] = max(entry[2], dt)
        entry[3].append(occurrence)
