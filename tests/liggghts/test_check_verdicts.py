"""`demdt check`'s verdict text, validity envelope and law fields on mixed-law scripts, and its CLI.

The pattern scripts (the CASES folder of test_check.py): 2 mm spheres, E = 5e7 Pa, rho 2500,
e = 0.5, dt = 10 us. At the default 0.5-10 m/s their maximum overlap at 10 m/s is 18-27 % of
the radius (outside the 10 % envelope), within it below about 3.7-4 m/s.
``lf_pair_only.in``: hooke pair with limitForce (e biased 10 % at dt -> 0: no step reaches 5 %)
and a hooke wall without it (6.6 % at 10 us: too large). ``wall_hooke_pair_hertz.in``: hertz
pair, hooke wall (characteristicVelocity 2 m/s). ``lf_wall_only.in``: hooke pair, hooke wall
with limitForce.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from demdt.cli.main import main
from demdt.liggghts.check import check_script, format_check
from demdt.model.validity import OVERLAP_UNRELIABLE_RATIO, contact_validity
from test_check import CASES   # the pattern-script folder, in one place

GRID = dict(speeds=3)   # default speed range 0.5-10 m/s and 24 phases (8 miss the hooke wall's worst phase)


def cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def pair_only():
    return check_script(CASES / "lf_pair_only.in", **GRID)


@pytest.fixture(scope="module")
def hooke_wall():
    return check_script(CASES / "wall_hooke_pair_hertz.in", **GRID)


@pytest.fixture(scope="module")
def base_1us(tmp_path_factory):
    """base.in (hertz pair and wall) at 1 us: safe at every speed, outside the envelope at 10 m/s."""
    path = tmp_path_factory.mktemp("check") / "base_1us.in"
    text = (CASES / "base.in").read_text()
    assert "timestep 1e-5\n" in text
    path.write_text(text.replace("timestep 1e-5\n", "timestep 1e-6\n"))
    return check_script(path, **GRID)


# ---------------------------------------------------------------------------------------
# 1. the envelope: the shared contact_validity, every contact outside it named

def test_envelope_is_the_shared_contact_validity(base_1us):
    r = base_1us
    assert r.status == "unreliable" and r.exit_code == 3
    outside = [c for c in r.contacts if c.max_overlap_ratio > OVERLAP_UNRELIABLE_RATIO]
    assert len(outside) == 2                       # the pair and the wall contact
    shared = contact_validity([c.max_overlap_ratio for c in r.contacts], [c.label for c in r.contacts],
                              r.binding_contact_index, at=" at 10 m/s")
    assert r.message.startswith(f"no reliable verdict: {shared.message}")
    assert "contacts outside the envelope: " + ", ".join(c.label for c in outside) in r.message
    # the speed below which every contact is within: the smallest envelope speed of the contacts outside
    assert r.reliable_up_to_m_s == min(c.envelope_speed_m_s for c in outside)
    assert 1.0 < r.reliable_up_to_m_s < 10.0


def test_unreliable_verdict_ends_with_the_speed_range_to_run(base_1us):
    r = base_1us
    v = r.reliable_up_to_m_s
    top = f"{math.floor(v * 100) / 100:.3g}"       # 3 digits, rounded down (v is between 1 and 10 m/s)
    assert float(top) <= v
    hint = f"If no collision in this script is faster than {top} m/s, run with --velocity 0.5..{top}."
    assert r.message.count(hint) == 1 and "ask for that speed range" not in r.message  # said once, with the flag
    again = check_script(CASES / "base.in", velocities=(0.5, float(top)), **GRID)
    assert again.validity_status != "unreliable"


# ---------------------------------------------------------------------------------------
# 2. TOO LARGE outranks the envelope: its warning does not contradict "use at most"

def test_too_large_warning_says_where_the_recommended_step_comes_from(hooke_wall):
    r = hooke_wall
    assert r.status == "too-large" and "use at most" in r.message and r.validity_status == "unreliable"
    assert not any("no time step computed for it is reliable" in w for w in r.warnings)
    (w,) = [w for w in r.warnings if "envelope" in w]
    top = f"{math.floor(r.reliable_up_to_m_s * 100) / 100:.3g}"
    assert w.startswith(f"the recommended step comes from a law used outside its validity envelope above {top} m/s")
    assert w.endswith(f"run with --velocity 0.5..{top}")
    assert r.validity_message == w


TWO_MATERIALS = """\
units si
atom_style granular
region reg block -0.1 0.1 -0.1 0.1 0 0.2 units box
create_box 2 reg
fix m1 all property/global youngsModulus peratomtype 1e9 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.5 0.5 0.5 0.5
fix m4 all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 5e-6
fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant 2500 radius constant 0.0005
fix pts2 all particletemplate/sphere 15485867 atom_type 2 density constant 2500 radius constant 0.002
fix pdd1 all particledistribution/discrete 32452843 2 pts1 0.5 pts2 0.5
fix ins all insert/pack seed 32452867 distributiontemplate pdd1 insert_every once overlapcheck yes all_in yes \
particles_in_region 100 region reg
fix integr all nve/sphere
"""


def test_too_large_set_by_a_contact_within_the_envelope_says_the_step_stands(tmp_path):
    # small stiff particles (E 1e9: 5.5 % overlap at 10 m/s) bind; the soft ones (18 %) are outside
    path = tmp_path / "two_materials.in"
    path.write_text(TWO_MATERIALS)
    r = check_script(path, **GRID)
    assert r.status == "too-large" and r.validity_status == "unreliable"
    binding = r.contacts[r.binding_contact_index]
    assert binding.max_overlap_ratio < OVERLAP_UNRELIABLE_RATIO
    outside = [c for c in r.contacts if c.max_overlap_ratio > OVERLAP_UNRELIABLE_RATIO]
    shared = contact_validity([c.max_overlap_ratio for c in r.contacts], [c.label for c in r.contacts],
                              r.binding_contact_index, at=" at 10 m/s")
    speed = min(c.envelope_speed_m_s for c in outside)
    assert r.reliable_up_to_m_s == speed
    top = f"{math.floor(speed * 100) / 100:.3g}"
    assert r.validity_message == (f"{shared.message}. If no collision in this script is faster than {top} m/s, "
                                  f"run with --velocity 0.5..{top}")
    assert r.validity_message in r.warnings
    assert f"the step is set by {binding.label}, which is within the envelope" in r.validity_message


# ---------------------------------------------------------------------------------------
# 3. one contact too large, another with no safe step

def test_too_large_keeps_the_reason_of_the_unreachable_contact(pair_only):
    r = pair_only
    assert r.status == "too-large" and r.exit_code == 1
    pair, wall = sorted(r.contacts, key=lambda c: c.kind)
    assert (pair.status, wall.status) == ("unreachable", "too-large")
    assert (f"no step reaches the target for {pair.label}: the linear law (model hooke) with limitForce on "
            "gives e = ") in r.message
    # the step for the contacts a step can make safe is given, and is the wall contact's own
    assert math.isnan(r.recommended_dt_s)
    assert r.recommended_dt_reachable_s == pytest.approx(wall.recommended_dt_s, rel=1e-12)
    assert "use at most 7.68 µs for the contacts a step can make safe" in r.message
    assert ("  demdt recommends             7.68 µs   (for the contacts a step can make safe; none for 1 contact, "
            "see above)") in format_check(r).splitlines()


def test_a_speed_independent_error_names_no_worst_speed(pair_only, hooke_wall):
    wall = next(c for c in pair_only.contacts if c.kind == "sphere-wall")
    e = wall.script_error_percent
    assert max(e) - min(e) <= 1e-6 * max(e)        # the linear law: the same error at every speed
    for r in (pair_only, hooke_wall):
        assert "(zplane) at every speed checked (target 5 %)" in r.message
        assert " m/s (target" not in r.message
    hertz = check_script(CASES / "uniform_dt50.in", **GRID)   # Hertz: the error depends on speed
    bad = max(hertz.contacts, key=lambda c: c.script_worst_error_percent)
    angle = f", {bad.script_worst_angle_deg:g} deg" if bad.script_worst_angle_deg else ""   # where it peaks
    assert f"at {bad.script_worst_speed_m_s:.3g} m/s{angle} (target 5 %)" in hertz.message


# ---------------------------------------------------------------------------------------
# 4. law fields: the pair style at top level (as before), every law in `laws`

def test_laws_of_a_hooke_wall_under_a_hertz_pair(hooke_wall):
    r = hooke_wall
    assert (r.model, r.no_tension, r.characteristic_velocity_m_s) == ("hertz-mindlin", False, None)
    assert [(x.law, x.no_tension, x.characteristic_velocity_m_s, x.applies_to) for x in r.laws] == [
        ("hertz-mindlin", False, None, ("sphere-sphere contacts",)), ("linear", False, 2.0, ("wall type 1",))]
    head = format_check(r).splitlines()[1]
    assert head == ("  Hertz-Mindlin (model hertz) for sphere-sphere contacts; linear (model hooke), "
                    "characteristicVelocity 2 m/s for wall type 1; velocity-verlet")
    d = r.to_dict()
    assert d["characteristic_velocity_m_s"] is None and d["laws"][1]["characteristic_velocity_m_s"] == 2.0


def test_limit_force_on_the_wall_only_is_named_in_the_header():
    r = check_script(CASES / "lf_wall_only.in", **GRID)
    assert r.no_tension is False                    # the pair style's
    assert [(x.no_tension, x.applies_to) for x in r.laws] == [(False, ("sphere-sphere contacts",)),
                                                              (True, ("wall type 1",))]
    assert "limitForce on (no tension), characteristicVelocity 2 m/s for wall type 1" in format_check(r)


def test_one_law_keeps_the_one_line_header(base_1us):
    assert format_check(base_1us).splitlines()[1] == "  Hertz-Mindlin (model hertz), velocity-verlet"


# ---------------------------------------------------------------------------------------
# 5, 6. the CLI

def test_radius_without_density_names_the_flag_given():
    code, out, err = cli("check", CASES / "base.in", "--radius", "2mm")
    assert code == 2 and out == ""
    assert "--radius: got '2mm'; given without --density" in err and "None" not in err
    code, _, err = cli("check", CASES / "base.in", "--density", "2500")
    assert code == 2 and "--density: got '2500'; given without --radius" in err


def test_api_radius_without_density_names_the_value_given():
    with pytest.raises(ValueError, match="radius: got 0.002; given without density"):
        check_script(CASES / "base.in", radius=0.002)


def test_check_cli_lives_in_the_cli_package():
    import demdt.cli.check as front
    import demdt.liggghts.check as domain

    assert callable(front.configure_parser) and callable(front.run)
    assert not hasattr(domain, "run") and not hasattr(domain, "configure_parser")
    code, out, _ = cli("check", "--help")
    assert code == 0 and "4 internal error" in " ".join(out.split())


def test_overlap_warning_goes_to_stderr_too():
    args = ("check", CASES / "wall_hooke_pair_hertz.in", "--speeds", "3")
    code, out, err = cli(*args)
    assert code == 1
    (line,) = err.splitlines()
    assert line.startswith("demdt check: warning: the recommended step comes from a law used outside")
    assert line[len("demdt check: warning: "):] in out          # stdout as before: the warning under the verdict
    code, out, err = cli(*args, "--json")
    d = json.loads(out)
    assert code == 1 and d["validity_status"] == "unreliable"
    assert err == f"demdt check: warning: {d['validity_message']}\n"


def test_no_warning_within_one_percent():
    code, _, err = cli("check", CASES / "base.in", "--velocity", "0.05..0.1", "--speeds", "2", "--phases", "4")
    assert code == 0 and err == ""


# ---------------------------------------------------------------------------------------
# 7. header cosmetics

def test_default_range_is_said_once_and_worst_is_over_the_speeds_checked(base_1us):
    head = format_check(base_1us).splitlines()[2]
    assert head.startswith("  speeds 0.5-10 m/s (the paper's default range: flow in chutes")
    assert head.count("0.5-10") == 1 and "((" not in head and ") (" not in head
    ok = check_script(CASES / "base.in", velocities=(0.5, 2.0), **GRID)
    assert ok.status == "ok" and "(worst at the speeds checked " in ok.message


@pytest.mark.parametrize("order", [1, -1])
def test_no_envelope_speed_when_a_contact_outside_has_none(order):
    from types import SimpleNamespace

    from demdt.liggghts.check import _validity

    rows = [SimpleNamespace(label="a", max_overlap_ratio=0.2, envelope_speed_m_s=3.0),
            SimpleNamespace(label="b", max_overlap_ratio=math.nan, envelope_speed_m_s=math.nan),   # no clean rebound
            SimpleNamespace(label="c", max_overlap_ratio=0.05, envelope_speed_m_s=math.nan)][::order]
    v = _validity(rows, None, 0.5, 10.0)
    assert v.status == "unreliable" and math.isnan(v.reliable_up_to_m_s)
    known = _validity([r for r in rows if r.label != "b"], None, 0.5, 10.0)
    assert known.reliable_up_to_m_s == 3.0
