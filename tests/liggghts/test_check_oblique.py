"""``demdt check`` runs what the script runs: ``tangential history`` with the script's friction over
the impact-angle axis of ``demdt recommend`` (docs/check.md, "Impact angles and friction").

The defaults are :class:`demdt.model.options.RunOptions`'s; a contact without the tangential spring
(``tangential off``, LIGGGHTS' default, ``no_history``, or mu = 0) is head-on equivalent; the
similarity groups give the steps of direct :func:`demdt.recommend` calls, oblique metrics included.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from demdt import Material, Pair
from demdt.advisor import recommend
from demdt.liggghts import Tangential, parse_text
from demdt.liggghts.check import check_script, format_check
from demdt.model.options import DEFAULT_ANGLES, DEFAULT_ANGLE_RANGE, DEFAULT_METRICS, RunOptions
from reader_helpers import CHECK_CASES, contact_pair, no_hang  # noqa: F401

BASE = (CHECK_CASES / "base.in").read_text()
QUICK = dict(velocities=(0.5, 2.0), speeds=3, phases=8)
TWO_SIZES = BASE.replace(
    "fix pdd1 all particledistribution/discrete 32452843 1 pts1 1.0",
    "fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant 2500 radius constant 0.004\n"
    "fix pdd1 all particledistribution/discrete 32452843 2 pts1 0.5 pts2 0.5")


def write(tmp_path, text, name="in.oblique"):
    path = tmp_path / name
    path.write_text(text + "run 1000\n")
    return path


def test_the_reader_keeps_each_tangential_model(tmp_path):
    s = parse_text(BASE + "run 1\n", tmp_path / "in.a")
    assert s.runs[0].tangential == Tangential("history") and s.runs[0].walls[0].tangential == Tangential("history")
    text = BASE.replace("model hertz tangential history\n", "model hertz tangential no_history tangential_damping off\n")
    text = text.replace("wall/gran model hertz tangential history primitive type 1 zplane 0.0",
                        "wall/gran model hooke primitive type 1 zplane 0.0 ktToKnUser on")
    text = text.replace("pair_coeff", "fix cv all property/global characteristicVelocity scalar 2.0\npair_coeff")
    s = parse_text(text + "run 1\n", tmp_path / "in.b")
    assert s.runs[0].tangential == Tangential("no_history", damping=False)
    assert s.runs[0].walls[0].tangential == Tangential("off", kt_to_kn_user=True)
    with pytest.raises(Exception, match="tangential_damping must be 'on' or 'off'"):
        parse_text(BASE.replace("tangential history\n", "tangential history tangential_damping yes\n"),
                   tmp_path / "in.c")


def test_defaults_are_the_run_options_of_recommend(tmp_path):
    r = check_script(write(tmp_path, BASE), **QUICK)
    lo, hi = RunOptions().impact_angle
    assert (lo, hi) == DEFAULT_ANGLE_RANGE and r.impact_angle_range_deg == DEFAULT_ANGLE_RANGE
    assert r.impact_angles_deg == tuple(np.linspace(lo, hi, DEFAULT_ANGLES)) and r.metric == DEFAULT_METRICS
    assert all(c.tangential == "history" and c.tangential_spring and c.friction == 0.5 for c in r.contacts)
    # every contact's step is recommend's on its own pair with the same question
    c = r.contacts[1]
    pair = contact_pair(r, c)
    direct = recommend([pair], velocity=QUICK["velocities"], speeds=3, phases=8, impact_angle=DEFAULT_ANGLE_RANGE,
                       rules_table=False)
    assert c.recommended_dt_s == pytest.approx(direct.dt_s, rel=1e-12)
    assert (c.binding_metric, c.binding_angle_deg, c.binding_speed_m_s) == (
        direct.binding.metric, direct.binding.impact_angle_deg, direct.binding.velocity_m_s)


def test_tangential_mode_lowers_the_stability_limit(tmp_path):
    # with friction and impact angles > 0 the limit includes the contact point's tangential-rotational
    # mode (omega_t^2/omega_n^2 = 3.5 k_t/k_n, the integrators' own analysis); head-on it does not
    path = write(tmp_path, BASE)
    oblique = check_script(path, **QUICK)
    head_on = check_script(path, impact_angle=0, **QUICK)
    off = check_script(write(tmp_path, BASE.replace(" tangential history", ""), "in.off"), **QUICK)
    for c, h, o in zip(oblique.contacts, head_on.contacts, off.contacts):
        assert c.tangential_spring and not h.tangential_spring and not o.tangential_spring
        assert o.stability_limit_s == pytest.approx(h.stability_limit_s, rel=1e-12)
        pair = contact_pair(oblique, c)
        for r, angle in ((c, DEFAULT_ANGLE_RANGE), (h, 0.0)):
            direct = recommend([pair], velocity=QUICK["velocities"], speeds=3, phases=8, impact_angle=angle,
                               rules_table=False)
            assert r.stability_limit_s == pytest.approx(direct.stability_limit_s, rel=1e-12)
        assert c.stability_limit_s < 0.65 * h.stability_limit_s


def test_without_the_tangential_spring_a_contact_is_head_on_equivalent(tmp_path):
    history = check_script(write(tmp_path, BASE), **QUICK)
    frictionless = check_script(write(tmp_path, BASE.replace("peratomtypepair 1 0.5\npair", "peratomtypepair 1 0"
                                                                                              "\npair"), "in.mu0"),
                                **QUICK)
    off = check_script(write(tmp_path, BASE.replace(" tangential history", ""), "in.off"), **QUICK)
    no_history = check_script(write(tmp_path, BASE.replace("tangential history", "tangential no_history"), "in.nh"),
                              **QUICK)
    assert [c.friction for c in frictionless.contacts] == [0.0, 0.0]
    for r in (frictionless, off, no_history):
        assert not any(c.tangential_spring for c in r.contacts)
        # the normal motion does not feel the tangential force: the same errors as with the spring
        assert [c.script_error_percent for c in r.contacts] == [c.script_error_percent for c in history.contacts]
        assert [c.recommended_dt_s for c in r.contacts] == [c.recommended_dt_s for c in off.contacts]
    assert "no tangential model (LIGGGHTS' default" in format_check(off)
    assert "tangential no_history (capped dashpot" in format_check(no_history)
    assert no_history.status == off.status != "incomplete"


def test_a_tangential_metric_of_no_history_is_not_checked(tmp_path):
    r = check_script(write(tmp_path, BASE.replace("tangential history", "tangential no_history")),
                     metric="restitution,spin", angles=3, **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3
    assert "tangential no_history" in r.message and "the spin error of" in r.message
    assert all(c.metrics == ("restitution",) for c in r.contacts)


@pytest.mark.slow
def test_oblique_similarity_groups_give_the_steps_of_direct_calls(tmp_path):
    # two sizes of one material: (R, R) and (2R, 2R) are the same collision in dimensionless form, so
    # are the two wall contacts; (R, 2R) is its own group. Spin binds (the tangential metric)
    question = dict(velocities=(0.5, 2.0), speeds=2, phases=6, angles=3, metric="restitution,spin")
    r = check_script(write(tmp_path, TWO_SIZES), **question)
    assert len(r.contacts) == 5 and r.status == "too-large"
    assert any(c.binding_metric == "spin" for c in r.contacts)
    bad = max(r.contacts, key=lambda c: c.script_worst_error_percent)
    assert f"% {bad.script_worst_metric} error for {bad.label} at " in r.message
    for c in r.contacts:
        direct = recommend([contact_pair(r, c)], velocity=(0.5, 2.0), speeds=2, phases=6, impact_angle=DEFAULT_ANGLE_RANGE,
                           angles=3, metric="restitution,spin", rules_table=False)
        assert c.recommended_dt_s == pytest.approx(direct.dt_s, rel=1e-9)
        assert c.recommended_error_percent == pytest.approx(direct.predicted_error_percent, rel=1e-9)
        assert (c.binding_metric, c.binding_angle_deg) == (direct.binding.metric, direct.binding.impact_angle_deg)
    small, big = (r.contacts[0], r.contacts[2]) if r.contacts[0].class_a == r.contacts[0].class_b else (None, None)
    assert small.recommended_dt_s / big.recommended_dt_s == pytest.approx(small.contact_time_s / big.contact_time_s,
                                                                          rel=1e-9)


def test_json_adds_the_angle_axis_and_keeps_the_old_keys(tmp_path):
    d = json.loads(json.dumps(check_script(write(tmp_path, BASE), **QUICK).to_dict()))
    for key in ("recommended_dt_s", "binding_metric", "binding_speed_m_s", "contacts", "laws", "model"):
        assert key in d
    assert d["metric"] == "restitution" and d["impact_angle_range_deg"] == [0.0, 80.0]
    assert len(d["impact_angles_deg"]) == DEFAULT_ANGLES and "binding_angle_deg" in d
    c = d["contacts"][0]
    for key in ("friction", "script_error_percent", "recommended_dt_s", "tangential", "tangential_spring",
                "binding_metric", "binding_angle_deg", "script_worst_angle_deg", "stability_limit_s", "metrics"):
        assert key in c


def test_cli_flags_are_recommends(tmp_path, capsys):
    from demdt.cli import main

    path = write(tmp_path, BASE)
    assert main(["check", str(path), "--velocity", "0.5..2", "--speeds", "3", "--phases", "8", "--impact-angle",
                 "0", "--json"]) in (0, 1)
    d = json.loads(capsys.readouterr().out)
    assert d["impact_angles_deg"] == [0.0] and not any(c["tangential_spring"] for c in d["contacts"])
    assert main(["check", str(path), "--velocity", "0.5..2", "--impact-angle", "0..30deg", "--angles", "4",
                 "--speeds", "3", "--phases", "8"]) in (0, 1)
    out = capsys.readouterr().out
    assert "4 impact angles 0-30 deg" in out and "binds" in out
    for flag, value in (("--impact-angle", "95"), ("--metric", "spim"), ("--angles", "2.5")):
        assert main(["check", str(path), flag, value]) == 2
        err = capsys.readouterr().err
        assert flag in err and len(err.strip().splitlines()) == 1


@pytest.mark.engine
@pytest.mark.skipif(shutil.which("liggghts") is None, reason="liggghts is not on PATH")
def test_liggghts_without_a_tangential_model_has_no_tangential_force():
    # what check reads a script naming no tangential model as: LIGGGHTS 3.8 then exerts no tangential
    # force (u' = u up to the turning normal's ~0.4 % in the lab frame), while tangential history with
    # mu = 0.3 takes a quarter of u away (the engine adapter's own script, with and without the model)
    from demdt.engines.liggghts import LiggghtsEngine

    pair = Pair.spheres(Material(7800.0, 2.1e11, 0.3, 0.75, friction=0.3), 0.03)
    engine = LiggghtsEngine()
    script = engine.script
    after = {}
    for name, edit in (("history", lambda t: t), ("none", lambda t: t.replace(" tangential history", ""))):
        engine.script = lambda s, dump_file="final.dump", edit=edit: edit(script(s, dump_file))
        r = engine.run_collision(pair, "hertz-mindlin", 2.0, 1e-6, friction=0.3, tangential_velocity=1.0)
        assert r.status == "ok"
        after[name] = r.tangential_velocity_after
    assert after["none"] == pytest.approx(1.0, abs=1e-2) and after["history"] < 0.8


def test_check_and_recommend_on_the_command_line_agree_on_the_same_contacts(tmp_path, capsys):
    # the same two contacts (2 mm spheres, E 5e7 Pa, nu 0.3, e 0.5, mu 0.5, and a wall of the same
    # material) asked the same question with each command's defaults: the same step
    from demdt.cli import main

    question = ["--velocity", "0.5..2", "--speeds", "3", "--phases", "8"]
    assert main(["check", str(write(tmp_path, BASE)), *question, "--json"]) in (0, 1)
    check = json.loads(capsys.readouterr().out)
    assert main(["recommend", "--density", "2500", "--youngs-modulus", "5e7", "--poisson-ratio", "0.3",
                 "--restitution", "0.5", "--friction", "0.5", "--radius", "2mm", "--wall", *question, "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert check["impact_angles_deg"] == rec["impact_angles_deg"] and check["metric"] == rec["metric"]
    assert check["metrics"] == list(rec["metrics"])
    assert check["recommended_dt_s"] == pytest.approx(rec["dt_s"], rel=1e-12)
    assert check["binding_angle_deg"] == rec["binding"]["impact_angle_deg"]
