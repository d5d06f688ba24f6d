"""`demdt check` verdicts on pattern scripts (tests/liggghts/scripts/check/) and its exit codes.

Speeds 0.5-2 m/s keep the maximum overlap of the soft (E = 5e7 Pa) test material below the
10 % validity limit, so the verdicts below are about the time step; safe steps at 0.5-2 m/s for
2 mm spheres, E 5e7 Pa, rho 2500: e = 0.5 -> 17.8 us, e = 0.1 -> 3.3 us, e = 0.9 -> 45.7 us;
0.5 mm, e = 0.5 -> 4.5 us (recommend, worst over phase).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from demdt.liggghts.check import EXIT_CODES, check_script, format_check
from reader_helpers import contact_pair

SCRIPTS = Path(__file__).resolve().parent / "scripts" / "check"
CASES = Path(__file__).resolve().parent / "scripts" / "cases"
QUICK = dict(velocities=(0.5, 2.0), speeds=3, phases=8)


def check(name, **kw):
    return check_script(SCRIPTS / name, **{**QUICK, **kw})


def verdict(r):
    return r.status, [c.status for c in r.contacts]


# ---------------------------------------------------------------------------------------
# D1: size distributions are checked at their smallest particle

def test_uniform_template_binds_on_its_smallest_particle():
    r = check("uniform_1e-5.in")
    assert r.status == "too-large" and r.exit_code == 1
    assert [c.radius for c in r.particle_classes] == [0.0005]
    assert r.recommended_dt_s == pytest.approx(4.46e-6, rel=0.02)


def test_uniform_and_its_minimum_give_the_same_verdict():
    a, b = check("uniform_1e-5.in"), check("uniform_min_1e-5.in")
    assert verdict(a) == verdict(b) == ("too-large", ["too-large", "too-large"])
    assert a.recommended_dt_s == pytest.approx(b.recommended_dt_s, rel=1e-12)


def test_gaussian_template_is_truncated_at_three_sigma():
    r = check("gaussian_1e-5.in")
    assert r.particle_classes[0].radius == pytest.approx(0.0005, rel=1e-12)
    assert r.status == "too-large"


def test_uniform_template_at_50us_default_range_is_too_large():
    # the case: 0.5-10 mm uniform at 50 us, called safe at 114 us from the mean size
    r = check_script(CASES / "uniform_dt50.in", speeds=3, phases=8)
    assert r.status == "too-large" and r.exit_code == 1
    assert r.recommended_dt_s < 15e-6
    m = check_script(CASES / "uniform_min_dt50.in", speeds=3, phases=8)
    assert verdict(m) == verdict(r)


def test_superquadric_is_checked_at_its_smallest_semi_axis():
    r = check("superquadric_shape.in")
    assert [c.radius for c in r.particle_classes] == [0.0005]
    assert r.status == "too-large"          # 0.5 mm needs ~4.5 us; taken as a 1 m sphere it was "OK"


# ---------------------------------------------------------------------------------------
# D2: every run counts (materials redefined, walls removed with unfix)

@pytest.mark.parametrize("name", ["redefine_e.in", "redefine_e_rev.in"])
def test_redefined_restitution_the_worst_binds(name):
    r = check(name)
    assert len(r.runs) == 2
    assert r.status == "too-large"
    b = r.contacts[r.binding_contact_index]
    assert b.restitution == 0.1 and b.status == "too-large"
    assert sorted({c.restitution for c in r.contacts}) == [0.1, 0.9]
    assert r.recommended_dt_s == pytest.approx(min(c.recommended_dt_s for c in r.contacts), rel=1e-9)
    assert all(c.status == "ok" for c in r.contacts if c.restitution == 0.9)


def test_unfixed_gate_still_counts():
    r = check("unfix_gate.in")
    gate = [c for c in r.contacts if c.wall_type == 2]
    assert len(gate) == 1 and gate[0].runs == (0,) and gate[0].restitution == 0.1
    assert gate[0].status == "too-large" and r.status == "too-large"
    assert r.contacts[r.binding_contact_index] is gate[0]


# ---------------------------------------------------------------------------------------
# D3: if/then/else; D5: loops

def test_timestep_inside_if_is_read():
    a, b = check("if_timestep.in"), check("if_timestep_expanded.in")
    assert a.timestep_s == b.timestep_s == 5e-5
    assert verdict(a) == verdict(b) == ("too-large", ["too-large", "too-large"])


def test_shared_if_cases_agree():
    a = check_script(CASES / "if_timestep.in", **QUICK)
    b = check_script(CASES / "if_timestep_expanded.in", **QUICK)
    assert verdict(a) == verdict(b) and a.status == "too-large"


def test_loop_checks_every_radius():
    r = check("loop_radius.in")
    assert sorted(c.radius for c in r.particle_classes) == [0.0005, 0.002, 0.004]
    assert len(r.runs) == 3
    by_radius = {r.particle_classes[c.class_a].radius: c.status for c in r.contacts if c.kind == "sphere-sphere"}
    assert by_radius == {0.004: "ok", 0.002: "ok", 0.0005: "too-large"}
    assert r.status == "too-large"
    small = r.contacts[r.binding_contact_index]
    assert r.particle_classes[small.class_a].radius == 0.0005


# ---------------------------------------------------------------------------------------
# immobile base layer

def test_base_layer_is_not_paired_with_itself():
    r = check("base_layer.in")
    base = [k for k, c in enumerate(r.particle_classes) if c.atom_type == 2]
    assert len(base) == 1 and r.immobile_classes == (base[0],)
    pairs = {(c.class_a, c.class_b) for c in r.contacts if c.kind == "sphere-sphere"}
    assert (base[0], base[0]) not in pairs
    assert any(base[0] in p for p in pairs)          # immobile x mobile is kept
    assert r.status == "ok" and r.exit_code == 0


def test_a_run_without_integrator_contributes_no_contacts():
    # run 1 inserts the base layer before any integrator: no collision happens in it. The base
    # (R 1 mm) against itself would need 12.3 us at 0.5-10 m/s and bind; the contacts that exist
    # need 14.7 us, and the script's 13.5 us is within that
    r = check_script(SCRIPTS / "base_inserted_first.in", velocities=(0.5, 10.0), speeds=5, phases=24)
    assert all(c.runs == (1,) for c in r.contacts)
    assert [run.integrated for run in r.runs] == [False, True]
    assert "(no integrator: no collisions)" in format_check(r).splitlines()[[
        k for k, line in enumerate(format_check(r).splitlines()) if line.startswith("  runs (2)")][0] + 1]
    assert len(r.contacts) == 3 and r.immobile_classes == (0,)
    assert r.recommended_dt_s == pytest.approx(14.7e-6, rel=0.01)
    assert [c.status for c in r.contacts] == ["ok"] * 3
    assert r.status == "unreliable"          # 10 m/s is outside the validity envelope for these soft spheres
    ok = check("base_inserted_first.in", velocities=(0.5, 1.5))
    assert ok.status == "ok" and ok.exit_code == 0


def test_no_run_integrates_anything_is_incomplete(tmp_path):
    text = (SCRIPTS / "base_inserted_first.in").read_text().replace("fix integr mobile nve/sphere\n", "")
    text = text.replace("run 1000", "fix integr mobile nve/sphere\nunfix integr\nrun 1000")
    (tmp_path / "still.in").write_text(text)
    r = check_script(tmp_path / "still.in", **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3 and not r.contacts
    assert "no particle moves during any run" in r.message


# ---------------------------------------------------------------------------------------
# speed: 20 size classes answer in one recommend per law group

def test_twenty_classes_every_contact_and_scaled_steps_match_recommend():
    from demdt.advisor import recommend

    r = check_script(CASES / "20classes.in", speeds=3, phases=8)
    assert len(r.particle_classes) == 20 and len(r.contacts) == 20 * 21 // 2 + 20
    assert r.status == "too-large"
    for k in (3, 150, 229):
        c = r.contacts[k]
        pair = contact_pair(r, c)
        direct = recommend([pair], velocity=r.velocity_range_m_s, speeds=3, phases=8, rules_table=False,
                           impact_angle=(0.0, 80.0))
        assert c.recommended_dt_s == pytest.approx(direct.dt_s, rel=1e-9)
        assert c.stability_limit_s == pytest.approx(direct.stability_limit_s, rel=1e-9)
    assert r.recommended_dt_s == pytest.approx(min(c.recommended_dt_s for c in r.contacts), rel=1e-9)
    smallest = min(range(20), key=lambda k: r.particle_classes[k].radius)
    b = r.contacts[r.binding_contact_index]
    assert (b.class_a, b.class_b) == (smallest, smallest)


# ---------------------------------------------------------------------------------------
# laws per contact, limitForce

def test_wall_keeps_its_own_limit_force():
    both = check_script(CASES / "lf_both.in", **QUICK)
    pair_only = check_script(CASES / "lf_pair_only.in", **QUICK)
    wall_only = check_script(CASES / "lf_wall_only.in", **QUICK)
    lf = lambda r: [(c.kind, c.no_tension) for c in r.contacts]  # noqa: E731
    assert lf(both) == [("sphere-sphere", True), ("sphere-wall", True)]
    assert lf(pair_only) == [("sphere-sphere", True), ("sphere-wall", False)]
    assert lf(wall_only) == [("sphere-sphere", False), ("sphere-wall", True)]


def test_hooke_limit_force_bias_is_explained_without_python_only_options():
    r = check_script(CASES / "lf_both.in", **QUICK)
    assert r.status == "unreachable" and r.exit_code == 1
    assert "calibrated" not in r.message and "damping=" not in r.message
    assert "limitForce on gives e = 0.55" in r.message and "dt -> 0" in r.message
    assert all(c.status == "unreachable" and math.isnan(c.recommended_dt_s) for c in r.contacts)


def test_wall_model_other_than_pair_model():
    r = check_script(CASES / "wall_hooke_pair_hertz.in", **QUICK)
    assert [(c.kind, c.law) for c in r.contacts] == [("sphere-sphere", "hertz-mindlin"), ("sphere-wall", "linear")]
    text = format_check(r)
    assert "hooke" in text.split("error of the script's step")[1].splitlines()[3]   # the wall row names its law


# ---------------------------------------------------------------------------------------
# validity envelope, exit codes, report

def test_overlap_above_ten_percent_is_unreliable():
    r = check_script(CASES / "base.in", speeds=3, phases=8)          # 2 mm, E 5e7 Pa at 10 m/s: ~21 %
    assert r.status == "unreliable" and r.exit_code == 3
    assert r.max_overlap_ratio > 0.10 and "no reliable verdict" in r.message
    ok = check_script(CASES / "base.in", **QUICK)                    # 0.5-2 m/s: ~6 %, a warning
    assert ok.status == "ok" and 0.01 < ok.max_overlap_ratio < 0.10
    assert any("maximum overlap" in w for w in ok.warnings)


def test_overlap_ratio_is_the_hertz_closed_form():
    from demdt.laws import hertz

    r = check_script(CASES / "base.in", velocities=2.0, speeds=1, phases=4)
    wall = r.contacts[1]
    assert wall.kind == "sphere-wall"
    # elastic Hertz max overlap (15 m v^2 / (16 E* sqrt(R)))^(2/5) bounds the damped one from above
    m = 2500 * 4 / 3 * math.pi * 0.002**3
    estar = 1 / (2 * (1 - 0.3**2) / 5e7)
    elastic = (15 * m * 4.0 / (16 * estar * math.sqrt(0.002))) ** 0.4
    assert elastic == pytest.approx(hertz.max_overlap_elastic(m, 4 / 3 * estar * math.sqrt(0.002), 2.0), rel=1e-12)
    assert 0.7 * elastic / 0.002 < wall.max_overlap_ratio < elastic / 0.002


def test_exit_codes_table():
    assert EXIT_CODES == {"ok": 0, "marginal": 1, "too-large": 1, "unreachable": 1, "incomplete": 3,
                          "unreliable": 3}


def test_given_speeds_and_target(tmp_path):
    r = check_script(CASES / "base.in", velocities=(1.0, 2.0), target_error=0.02, speeds=2, phases=8)
    assert r.velocity_range_m_s == (1.0, 2.0) and r.velocity_note == "given"
    assert r.target_error_percent == 2.0
    assert [c.speeds_m_s for c in r.contacts] == [(1.0, 2.0)] * 2
    one = check_script(CASES / "base.in", velocities=3.0, speeds=2, phases=4)
    assert one.velocity_range_m_s == (3.0, 3.0) and one.contacts[0].speeds_m_s == (3.0,)


@pytest.mark.parametrize("kw", [dict(speeds=2.5), dict(phases=7.5), dict(speeds=0), dict(phase="best"),
                                dict(phase=1.0), dict(target_error=1.5), dict(velocities=(2.0, 1.0)),
                                dict(radius=0.001)])
def test_bad_arguments(kw):
    from demdt import DemdtInputError

    with pytest.raises(DemdtInputError):
        check_script(CASES / "base.in", **{**QUICK, **kw})


def test_report_text_and_json():
    r = check("redefine_e.in")
    text = format_check(r)
    assert text.startswith("demdt check") and "TIME STEP TOO LARGE:" in text and "runs (2):" in text
    d = json.loads(json.dumps(r.to_dict()))
    assert d["status"] == "too-large" and d["exit_code"] == 1 and len(d["runs"]) == 2
    assert d["binding_contact_index"] == r.binding_contact_index


def test_cli_exit_codes_and_flags(capsys):
    from demdt.cli import main

    assert main(["check", str(SCRIPTS / "redefine_e.in"), "--velocity", "0.5..2", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "too-large"
    assert main(["check", str(CASES / "base.in"), "--velocity", "0.5..2"]) == 0
    assert "OK:" in capsys.readouterr().out
    assert main(["check", str(CASES / "base.in")]) == 3
    assert "UNRELIABLE:" in capsys.readouterr().out
    assert main(["check", str(CASES / "base.in"), "--radius", "1mm"]) == 2
    assert "--density" in capsys.readouterr().err
    assert main(["check", str(CASES / "base.in"), "--phase", "2"]) == 2
    assert "--phase" in capsys.readouterr().err
    assert main(["check", str(CASES / "base.in"), "--speeds", "2.5"]) == 2      # never truncated to 2
    assert "--speeds" in capsys.readouterr().err
    assert main(["check", str(CASES / "base.in"), "--velocity", "0.5..2", "--speeds", "2", "--phases", "4",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["contacts"][0]["speeds_m_s"] == [0.5, 2.0]


# ---------------------------------------------------------------------------------------
# errors next to the target: never printed as the target when they differ from it

def test_headline_error_is_never_rounded_onto_the_target():
    # head-on at 0.5-1 m/s the worst error is 10.433 %: with a 10.4 % target, 3 digits printed it as the target
    first = check("uniform_1e-5.in", velocities=(0.5, 1.0), impact_angle=0)
    worst = max(c.script_worst_error_percent for c in first.contacts)
    target = float(f"{worst:.3g}")
    assert worst > target
    r = check("uniform_1e-5.in", velocities=(0.5, 1.0), target_error=target / 100, impact_angle=0)
    assert r.status == "too-large"
    assert f"gives {worst:.4g} % error" in r.message and f"(target {target:g} %)" in r.message
    assert f"gives {target:g} % error" not in r.message


def test_error_next_to_the_target_gets_the_digits_it_needs():
    from demdt.liggghts.check import _pct

    assert _pct(5.004, 5.0) == "5.004 %" and _pct(5.00004, 5.0) == "5.00004 %"
    assert _pct(4.99996, 5.0) == "4.99996 %" and _pct(5.0, 5.0) == "5 %"
    assert _pct(3.8312, 5.0) == "3.831 %" and _pct(3.8312) == "3.83 %"
