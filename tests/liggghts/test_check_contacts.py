"""The contact set of a script's run states (demdt.liggghts.check_contacts), on RunStates built here."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from demdt import Material
from demdt.liggghts import Location, ParticleClass, RunState, WallSpec, parse_script
from demdt.liggghts.check import check_script
from demdt.liggghts.check_contacts import ContactLaw, script_contacts

HERE = Path("in.test")
SOFT = Material(1.0, 5e7, 0.3, 0.5)
QUICK = dict(velocities=(0.5, 2.0), speeds=3, phases=8)


def loc(line):
    return Location(HERE, line)


def state(classes, walls=(), dt=1e-5, e=((0.5, 0.5), (0.5, 0.5)), model="hertz-mindlin", limit_force=False,
          line=100, immobile=None, integrated=True):
    return RunState(location=loc(line), context="", timestep_s=dt, model=model, limit_force=limit_force,
                    integrated=integrated, immobile=frozenset(c for c in classes if c.atom_type == 2)
                    if immobile is None else frozenset(immobile),
                    characteristic_velocity=2.0, materials={1: SOFT, 2: SOFT}, restitution_matrix=e,
                    particle_classes=tuple(classes), walls=tuple(walls))


MOBILE = ParticleClass(1, 0.002, 2500.0, loc(10))
SMALL = ParticleClass(1, 0.0005, 2500.0, loc(11))
BASE = ParticleClass(2, 0.003, 2500.0, loc(12))
BASE2 = ParticleClass(2, 0.004, 2500.0, loc(13))
FLOOR = WallSpec(1, "zplane", loc(20), "hertz-mindlin", False)


def pairs(contacts, classes):
    out = []
    for c in contacts:
        o = c.occurrences[0]
        out.append((classes[o.class_a].radius, None if o.class_b is None else classes[o.class_b].radius))
    return out


def test_immobile_classes_are_not_paired_with_each_other_or_walls():
    contacts, classes, walls = script_contacts([state([MOBILE, BASE, BASE2], [FLOOR])])
    assert pairs(contacts, classes) == [(0.002, 0.002), (0.002, 0.003), (0.002, 0.004), (0.002, None)]
    assert walls == (FLOOR,)


def test_a_run_without_integrator_gives_no_contacts():
    still = state([MOBILE, SMALL], [FLOOR], integrated=False, line=100)
    moving = state([MOBILE], [FLOOR], line=200)
    contacts, classes, _ = script_contacts([still, moving])
    assert len(classes) == 2 and all(c.runs == (1,) for c in contacts)
    assert pairs(contacts, classes) == [(0.002, 0.002), (0.002, None)]


def test_each_wall_keeps_its_own_law():
    soft_wall = WallSpec(1, "zplane", loc(21), "linear", True)
    contacts, _, _ = script_contacts([state([MOBILE], [FLOOR, soft_wall], limit_force=True)])
    assert [c.law for c in contacts] == [ContactLaw("hertz-mindlin", True, None),
                                          ContactLaw("hertz-mindlin", False, None),
                                          ContactLaw("linear", True, 2.0, tangential_stiffness_ratio=1.0)]


def test_identical_contacts_merge_across_runs_at_their_largest_step():
    a = state([MOBILE, SMALL], [FLOOR], dt=1e-6, line=100)
    b = state([SMALL, MOBILE], [FLOOR], dt=3e-6, line=200)          # same contacts, classes listed the other way
    contacts, classes, _ = script_contacts([a, b])
    assert len(contacts) == 5 and len(classes) == 2
    assert all(c.timestep_s == 3e-6 and c.runs == (0, 1) for c in contacts)


def test_changed_restitution_gives_new_contacts():
    a = state([MOBILE], [FLOOR])
    b = state([MOBILE], [FLOOR], e=((0.1, 0.5), (0.5, 0.5)))
    contacts, _, _ = script_contacts([a, b])
    assert [(c.pair.restitution, c.runs) for c in contacts] == [(0.5, (0,)), (0.5, (0,)), (0.1, (1,)), (0.1, (1,))]


def _setup(*runs):
    base = parse_script(Path(__file__).resolve().parent / "scripts" / "check" / "uniform_min_1e-5.in")
    return dataclasses.replace(base, runs=tuple(runs), timestep_s=max(r.timestep_s for r in runs))


def test_each_contact_is_checked_at_the_step_of_its_own_runs():
    # 0.5 mm needs ~4.5 us, 2 mm ~17.8 us: the small class only during the 1 us run is safe
    fine = state([SMALL], dt=1e-6, line=100)
    coarse = state([MOBILE], dt=1e-5, line=200)
    r = check_script(HERE, setup=_setup(fine, coarse), **QUICK)
    assert [(c.timestep_s, c.status) for c in r.contacts] == [(1e-6, "ok"), (1e-5, "ok")]
    assert r.status == "ok" and len(r.runs) == 2
    both = state([SMALL, MOBILE], dt=1e-5, line=300)
    r2 = check_script(HERE, setup=_setup(fine, both), **QUICK)
    assert r2.status == "too-large"
    assert r2.contacts[r2.binding_contact_index].timestep_s == 1e-5


def test_base_layer_gives_no_spurious_marginal():
    # the base (R 3 mm, e = 0.1 with itself) would need ~5 us; it never collides with itself
    e = ((0.5, 0.5), (0.5, 0.1))
    r = check_script(HERE, setup=_setup(state([MOBILE, BASE], [FLOOR], e=e)), **QUICK)
    assert r.status == "ok" and all(c.restitution == 0.5 for c in r.contacts)
    r2 = check_script(HERE, setup=_setup(state([MOBILE, BASE], [FLOOR], e=e, immobile=())), **QUICK)
    assert r2.status == "too-large"


# ---------------------------------------------------------------------------------------
# model hooke/stiffness: per-type-pair kn and damping, mapped exactly onto the linear law

STIFF = Path(__file__).resolve().parent / "scripts" / "check" / "hooke_stiffness.in"


def _stiff_contacts(tmp_path, *replacements):
    from demdt.liggghts import parse_text

    text = STIFF.read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    problems: list = []
    contacts, classes, walls = script_contacts(parse_text(text, tmp_path / "in.stiff").runs, problems=problems)
    return contacts, problems


def _damping(contact):
    from demdt.laws import get_law

    return get_law("linear").constants(contact.pair, stiffness=contact.law.stiffness).damping


def test_hooke_stiffness_gives_the_linear_law_with_kn_and_the_scripts_damping(tmp_path):
    contacts, problems = _stiff_contacts(tmp_path)
    (sphere, wall) = contacts
    assert not problems and sphere.law == ContactLaw("linear", False, None, stiffness=2000.0, tangential="history",
                                                     tangential_stiffness_ratio=1.0)
    assert _damping(sphere) == pytest.approx(0.05, rel=1e-12)        # gamman_abs of types 1-1, N s/m
    m = sphere.pair.effective_mass
    zeta = 0.05 / (2 * math.sqrt(m * 2000.0))
    assert sphere.pair.restitution == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-14)
    assert wall.law == ContactLaw("hertz-mindlin", False, None, tangential="history") and wall.pair.restitution == 0.5
    # the wall with model hooke/stiffness too: kn and gamman_abs of types 1-2
    contacts, _ = _stiff_contacts(tmp_path, ("wall/gran model hertz", "wall/gran model hooke/stiffness"),
                                  ("zplane 0.0", "zplane 0.0 absolute_damping on"))
    assert contacts[1].law.stiffness == 3000.0 and _damping(contacts[1]) == pytest.approx(0.08, rel=1e-12)


def test_hooke_stiffness_without_absolute_damping_multiplies_gamman_by_the_effective_mass(tmp_path):
    contacts, _ = _stiff_contacts(tmp_path, (" absolute_damping on", ""), ("gamman_abs", "gamman"),
                                  ("gammat_abs", "gammat"))
    sphere = contacts[0]
    assert _damping(sphere) == pytest.approx(0.05 * sphere.pair.effective_mass, rel=1e-12)


def test_overdamped_hooke_stiffness_contact_is_left_out_and_named(tmp_path):
    contacts, problems = _stiff_contacts(tmp_path, ("gamman_abs peratomtypepair 2 0.05",
                                                    "gamman_abs peratomtypepair 2 5"))
    assert [c.law.law for c in contacts] == ["hertz-mindlin"]
    assert len(problems) == 1 and "overdamped" in problems[0] and "kn 2000 N/m" in problems[0]
