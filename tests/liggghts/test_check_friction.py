"""Friction from the script (``fix property/global coefficientFriction``) and the shared contact set.

The reader takes mu per type pair like coefficientRestitution; each contact's pair carries it (the
JSON and the report show it); identical contacts with different mu stay apart. A head-on
collision does not feel mu, so the verdict does not depend on it. Where these tests claim what
LIGGGHTS accepts or refuses, test_friction_as_liggghts_runs_it runs LIGGGHTS. (With a tangential
metric mu matters: tests/liggghts/test_check_oblique.py.)
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from demdt import DemdtInputError, Material, Pair
from demdt.liggghts import Location, ParticleClass, RunState, WallSpec, parse_text
from demdt.liggghts.check import check_script
from demdt.liggghts.check_contacts import run_contact_set, script_contacts
from demdt.liggghts.check_report import format_check
from demdt.model.contactset import ContactSet
from reader_helpers import CHECK_CASES, no_hang  # noqa: F401

BASE = (CHECK_CASES / "base.in").read_text()
FRICTION_LINE = "fix m4 all property/global coefficientFriction peratomtypepair 1 0.5"
QUICK = dict(velocities=(0.5, 2.0), speeds=3, phases=8)
LIGGGHTS = shutil.which("liggghts")
E_LINE = "coefficientRestitution peratomtypepair 1 0.5"
E_LINE_2 = "coefficientRestitution peratomtypepair 2 0.5 0.5 0.5 0.5"


def script(friction_line: str | None = FRICTION_LINE, extra: str = "", old: str = "", new: str = "") -> str:
    text = BASE.replace(FRICTION_LINE, friction_line or "").replace(old, new) + extra
    return text + "run 1000\n"


def parse(tmp_path, text):
    return parse_text(text, tmp_path / "in.friction")


# ---------------------------------------------------------------------------------------
# the reader

def test_friction_matrix_becomes_the_material_and_the_pair_lookup(tmp_path):
    s = parse(tmp_path, script(FRICTION_LINE.replace("0.5", "0.37")))
    run = s.runs[0]
    assert run.friction(1, 1) == 0.37 and run.friction_matrix == ((0.37,),)
    assert s.materials[1].friction == 0.37
    contacts, _, _ = script_contacts(s.runs)
    assert [c.pair.friction for c in contacts] == [0.37, 0.37]          # sphere-sphere, sphere-wall


def test_two_types_each_pair_gets_its_own_mu(tmp_path):
    two = script(extra="") \
        .replace("create_box 1 reg", "create_box 2 reg") \
        .replace("youngsModulus peratomtype 5e7", "youngsModulus peratomtype 5e7 5e7") \
        .replace("poissonsRatio peratomtype 0.3", "poissonsRatio peratomtype 0.3 0.3") \
        .replace(E_LINE, E_LINE_2) \
        .replace(FRICTION_LINE, "fix m4 all property/global coefficientFriction peratomtypepair 2 0.2 0.6 0.6 0.9") \
        .replace("primitive type 1 zplane", "primitive type 2 zplane")
    s = parse(tmp_path, two)
    assert [s.runs[0].friction(a, b) for a, b in ((1, 1), (1, 2), (2, 1), (2, 2))] == [0.2, 0.6, 0.6, 0.9]
    contacts, _, _ = script_contacts(s.runs)
    assert [(c.kind, c.pair.friction) for c in contacts] == [("sphere-sphere", 0.2), ("sphere-wall", 0.6)]


def test_bad_friction_is_refused_naming_the_value(tmp_path):
    # LIGGGHTS 3.8 runs a negative mu (test_friction_as_liggghts_runs_it); no Coulomb law has one
    with pytest.raises(DemdtInputError) as err:
        parse(tmp_path, script(FRICTION_LINE.replace("0.5", "-0.1")))
    assert "coefficientFriction between types 1 and 1 is -0.1; it must be finite and >= 0" in str(err.value)
    with pytest.raises(DemdtInputError) as err:
        parse(tmp_path, script(FRICTION_LINE.replace("0.5", "inf")))
    assert "coefficientFriction: value 1: expected a number, got 'inf'" in str(err.value)


def test_zero_friction_is_valid(tmp_path):
    s = parse(tmp_path, script(FRICTION_LINE.replace("0.5", "0")))
    assert s.runs[0].friction(1, 1) == 0.0


def test_matrix_larger_than_the_types_is_a_liggghts_refusal(tmp_path):
    s = parse(tmp_path, script("fix m4 all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5"))
    assert any(f.kind == "liggghts-refuses" and "coefficientFriction is 2x2 for 1 atom types" in f.message
               for f in s.findings)


def test_matrix_smaller_than_the_types_is_an_error(tmp_path):
    text = script().replace("create_box 1 reg", "create_box 2 reg") \
        .replace("youngsModulus peratomtype 5e7", "youngsModulus peratomtype 5e7 5e7") \
        .replace("poissonsRatio peratomtype 0.3", "poissonsRatio peratomtype 0.3 0.3") \
        .replace(E_LINE, E_LINE_2)
    with pytest.raises(DemdtInputError) as err:
        parse(tmp_path, text)
    assert "coefficientFriction is 1x1 but create_box" in str(err.value)


def test_no_friction_with_tangential_history_is_a_liggghts_refusal_and_uses_the_default(tmp_path):
    s = parse(tmp_path, script(None))
    assert any(f.kind == "liggghts-refuses" and "tangential history without" in f.message for f in s.findings)
    assert any("coefficientFriction': demdt uses the materials' default friction mu = 0.5" in n for n in s.notes)
    assert s.runs[0].friction(1, 1) is None and s.materials[1].friction == 0.5


def test_no_friction_without_a_tangential_model_is_only_a_note(tmp_path):
    s = parse(tmp_path, script(None).replace(" tangential history", ""))
    assert not any(f.kind == "liggghts-refuses" for f in s.findings)
    assert any("demdt uses the materials' default friction" in n for n in s.notes)


def test_friction_redefined_between_runs_counts_in_each_run(tmp_path):
    extra = ("run 1000\nunfix m4\n"
             "fix m5 all property/global coefficientFriction peratomtypepair 1 0.2\n")
    s = parse(tmp_path, script(extra=extra))
    assert [r.friction(1, 1) for r in s.runs] == [0.5, 0.2]
    contacts, _, _ = script_contacts(s.runs)
    # identical bodies, different mu: separate contacts, each active in its own run
    assert [(c.kind, c.pair.friction, c.runs) for c in contacts] == [
        ("sphere-sphere", 0.5, (0,)), ("sphere-wall", 0.5, (0,)),
        ("sphere-sphere", 0.2, (1,)), ("sphere-wall", 0.2, (1,))]


# ---------------------------------------------------------------------------------------
# check: mu is shown, and a head-on verdict does not depend on it

@pytest.mark.parametrize("angle", [0.0, None])
def test_normal_verdict_does_not_depend_on_friction_and_each_contact_shows_its_mu(tmp_path, angle):
    # head-on (angle 0) a collision does not feel mu; over the default angles the normal metric does
    # not either (fixed normal) and the tangential mode's stability limit depends on mu > 0 only
    results = []
    for mu in ("0.05", "0.9"):
        path = tmp_path / f"in.mu{mu}"
        path.write_text(script(FRICTION_LINE.replace("0.5", mu)))
        r = check_script(path, impact_angle=angle, **QUICK)
        results.append(r)
        assert [c.friction for c in r.contacts] == [float(mu)] * 2
        assert [c["friction"] for c in json.loads(json.dumps(r.to_dict()))["contacts"]] == [float(mu)] * 2
        header = next(line for line in format_check(r).splitlines() if "ovl/R" in line)
        rows = [line for line in format_check(r).splitlines() if line.strip().startswith("#1 +")]
        assert header.split()[-2] == "mu" and [row.split()[-2] for row in rows] == [mu] * 2
    a, b = results
    assert a.status == b.status and a.exit_code == b.exit_code
    assert a.recommended_dt_s == b.recommended_dt_s
    assert [c.script_error_percent for c in a.contacts] == [c.script_error_percent for c in b.contacts]


# ---------------------------------------------------------------------------------------
# the contacts are the shared ContactSet's

SOFT = Material(2500.0, 5e7, 0.3, 0.5, friction=0.3)
HARD = Material(2500.0, 2e8, 0.25, 0.5, friction=0.3)


def test_each_run_is_enumerated_by_the_shared_contact_set():
    here = Path("in.test")
    big = ParticleClass(1, 0.002, 2500.0, Location(here, 10))
    small = ParticleClass(2, 0.0005, 2500.0, Location(here, 11))
    floor = WallSpec(2, "zplane", Location(here, 20))
    run = RunState(location=Location(here, 100), context="", timestep_s=1e-6, model="hertz-mindlin",
                   limit_force=False, characteristic_velocity=None, materials={1: SOFT, 2: HARD},
                   restitution_matrix=((0.5, 0.6), (0.6, 0.7)), friction_matrix=((0.1, 0.2), (0.2, 0.3)),
                   particle_classes=(big, small), walls=(floor,))
    cs = run_contact_set(run, [big, small])
    assert isinstance(cs, ContactSet)
    assert [(c.kind, c.pair.restitution, c.pair.friction) for c in cs.contacts] == [
        ("sphere-sphere", 0.5, 0.1), ("sphere-sphere", 0.6, 0.2), ("sphere-sphere", 0.7, 0.3),
        ("sphere-wall", 0.6, 0.2), ("sphere-wall", 0.7, 0.3)]
    contacts, _, _ = script_contacts([run])
    # the same pairs (a sphere pair with its smaller sphere first), law for law
    expected = [Pair.spheres(SOFT, 0.002, restitution=0.5, friction=0.1),
                Pair.spheres(HARD, 0.0005, SOFT, 0.002, restitution=0.6, friction=0.2),
                Pair.spheres(HARD, 0.0005, restitution=0.7, friction=0.3),
                Pair.sphere_wall(SOFT, 0.002, HARD, restitution=0.6, friction=0.2),
                Pair.sphere_wall(HARD, 0.0005, HARD, restitution=0.7, friction=0.3)]
    assert [c.pair for c in contacts] == expected


# ---------------------------------------------------------------------------------------
# what LIGGGHTS 3.8 does (runs it)

def _liggghts(text: str) -> tuple[int, str]:
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.t").write_text(text.replace("run 1000", "run 1"))
        proc = subprocess.run([LIGGGHTS, "-in", "in.t", "-log", "none", "-echo", "none"], cwd=tmp,
                              capture_output=True, timeout=120)
        return proc.returncode, proc.stdout.decode("latin-1") + proc.stderr.decode("latin-1")


@pytest.mark.engine
@pytest.mark.skipif(LIGGGHTS is None, reason="liggghts is not on PATH")
def test_friction_as_liggghts_runs_it():
    rc, out = _liggghts(script(None))
    assert "Could not locate a fix/property storing value(s) for coefficientFriction" in out, out[-2000:]
    rc, out = _liggghts(script(None).replace("tangential history", "tangential no_history"))
    assert "Could not locate a fix/property storing value(s) for coefficientFriction" in out, out[-2000:]
    rc, out = _liggghts(script(None).replace(" tangential history", ""))
    assert "ERROR" not in out and "Loop time" in out, out[-2000:]
    # none named runs as 'tangential off' does (no tangential force, no friction needed): check reads
    # a script without a tangential model as off (test_check_oblique.py)
    rc, out = _liggghts(script(None).replace("tangential history", "tangential off"))
    assert "ERROR" not in out and "Loop time" in out, out[-2000:]
    rc, out = _liggghts(script("fix m4 all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5"))
    assert "Length not correct for variable coefficientFriction" in out, out[-2000:]
    for mu in ("0", "-0.1"):                  # LIGGGHTS accepts both (demdt refuses a negative mu)
        rc, out = _liggghts(script(FRICTION_LINE.replace("0.5", mu)))
        assert "ERROR" not in out and "Loop time" in out, out[-2000:]
