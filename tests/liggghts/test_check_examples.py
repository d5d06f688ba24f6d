"""`demdt check` on the example scripts (examples/liggghts/): contacts, figures, report, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from demdt.liggghts.check import LIGGGHTS_HERTZ_FACTOR, check_script, format_check

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "liggghts"
CASES = Path(__file__).resolve().parent / "scripts" / "check"


@pytest.fixture(scope="module")
def mill_check():
    return check_script(EXAMPLES / "ball_mill.liggghts")


@pytest.fixture(scope="module")
def hopper_check():
    return check_script(EXAMPLES / "hopper_glass_beads.liggghts")


def test_ball_mill_contacts_and_verdict(mill_check):
    r = mill_check
    assert r.status == "ok" and r.exit_code == 0
    assert r.timestep_s == 5e-6
    assert r.model == "hertz-mindlin" and r.no_tension is True and r.integrator == "velocity-verlet"
    # 2 classes: 3 sphere-sphere contacts, and one wall material (type 2) for each class
    assert [(c.kind, c.class_a, c.class_b, c.wall_type) for c in r.contacts] == [
        ("sphere-sphere", 0, 0, None), ("sphere-sphere", 0, 1, None), ("sphere-sphere", 1, 1, None),
        ("sphere-wall", 0, None, 2), ("sphere-wall", 1, None, 2)]
    assert [c.restitution for c in r.contacts] == [0.75, 0.75, 0.75, 0.70, 0.70]
    # limitForce on the pair style only: the walls (no limitForce of their own) do not limit the force
    assert [c.no_tension for c in r.contacts] == [True, True, True, False, False]
    # vmax 6 in fix check/timestep/gran -> speeds up to 2 x 6 m/s
    assert r.velocity_range_m_s == (0.5, 12.0)
    assert "2 x the vmax" in r.velocity_note
    for c in r.contacts:
        assert len(c.script_error_percent) == 5
        assert c.script_worst_error_percent == max(c.script_error_percent) < r.target_error_percent
        assert r.timestep_s <= c.recommended_dt_s
        assert c.fraction_of_rayleigh == pytest.approx(r.timestep_s / c.rayleigh_time_s)
        assert c.fraction_of_hertz == pytest.approx(r.timestep_s / c.hertz_time_s)
    assert r.recommended_dt_s == pytest.approx(min(c.recommended_dt_s for c in r.contacts), rel=1e-12)
    assert r.contacts[r.binding_contact_index].recommended_dt_s == pytest.approx(r.recommended_dt_s, rel=1e-12)
    assert r.binding_contact == r.contacts[r.binding_contact_index].label


def test_matches_collide_and_recommend_directly(mill_check):
    import demdt
    from demdt.advisor import recommend
    from demdt.batch import collide
    from demdt.liggghts import parse_script

    s = parse_script(EXAMPLES / "ball_mill.liggghts")
    small = s.particle_classes[1]
    row = mill_check.contacts[4]
    assert row.kind == "sphere-wall" and row.class_a == 1 and row.no_tension is False
    assert row.tangential == "history" and row.tangential_spring and row.friction == s.runs[0].friction(1, 2)
    wall = demdt.Pair.sphere_wall(s.material_for(small), small.radius, s.materials[2], restitution=0.70,
                                  friction=row.friction)
    # impact speeds |V| x the default angles 0, 10, ..., 80 deg: the normal motion is the head-on one at V cos
    speeds, theta = np.geomspace(0.5, 12.0, 5), np.radians(np.linspace(0.0, 80.0, 9))
    normal = speeds[:, None] * np.cos(theta)[None, :]
    normal[:, 0] = speeds
    res = collide(pair=wall, velocity=normal[:, :, None], dt=5e-6, phase=(np.arange(24) / 24)[None, None, :],
                  law="hertz-mindlin", no_tension=False, integrator="velocity-verlet")
    assert row.script_error_percent == pytest.approx(tuple(res.error_percent.max(axis=(1, 2))), rel=1e-12)
    rec = recommend([wall], velocity=(0.5, 12.0), no_tension=False, rules_table=False, impact_angle=(0.0, 80.0))
    assert row.recommended_dt_s == pytest.approx(rec.dt_s, rel=1e-9)
    assert (row.binding_metric, row.binding_angle_deg) == (rec.binding.metric, rec.binding.impact_angle_deg)
    assert row.stability_limit_s == pytest.approx(rec.stability_limit_s, rel=1e-12)


def test_liggghts_hertz_figure(mill_check):
    r = mill_check
    assert LIGGGHTS_HERTZ_FACTOR == pytest.approx(1.3195, abs=1e-4)
    for x, c in zip(r.liggghts_hertz, r.particle_classes):
        # fix_check_timestep_gran.cpp: meff = 4/3 pi r^3 rho, reff = r/2, Yeff of the type pair,
        # t = 2.87 (meff^2 / (reff Yeff^2 v_rel))^0.2 with v_rel = 12 m/s here
        m = 4.0 * c.radius**3 * math.pi / 3.0 * c.density
        y = 1.0 / (2 * (1 - 0.3**2) / 2.1e11)
        t = 2.87 * (m * m / (c.radius / 2 * y * y * 12.0)) ** 0.2
        assert x.liggghts_hertz_time_s == pytest.approx(t, rel=1e-12)
        assert x.liggghts_hertz_time_s / x.correct_hertz_time_s == pytest.approx(2**0.4, rel=1e-12)
        assert x.fraction_of_correct_hertz == pytest.approx(r.timestep_s / x.correct_hertz_time_s)
    # the corrected figure agrees with the exact Hertz time of the like-like contact (2.87 vs 2.868)
    assert r.liggghts_hertz[0].correct_hertz_time_s == pytest.approx(r.contacts[0].hertz_time_s, rel=2e-3)
    assert r.liggghts_fraction_hertz_limit == 0.2
    assert r.liggghts_would_warn_hertz is False and r.correct_hertz_exceeds_limit is False


def test_hopper_step_too_large(hopper_check):
    r = hopper_check
    assert r.status == "too-large" and r.exit_code == 1
    assert r.model == "linear" and r.characteristic_velocity_m_s == pytest.approx(math.sqrt(2 * 9.81 * 0.2))
    assert r.velocity_range_m_s == (0.5, 10.0)
    assert r.recommended_dt_s < r.timestep_s
    worst = max(r.contacts, key=lambda c: c.script_worst_error_percent)
    assert worst.kind == "sphere-wall" and worst.class_a == 1 and worst.status == "too-large"
    assert "use at most" in r.message
    assert r.liggghts_fraction_hertz_limit is None and r.liggghts_would_warn_hertz is None


def test_json_and_text(mill_check):
    d = json.loads(json.dumps(mill_check.to_dict()))
    assert d["status"] == "ok" and d["exit_code"] == 0 and d["timestep_s"] == 5e-6
    assert d["particle_classes"][0] == {"atom_type": 1, "radius_m": 0.02, "density_kg_m3": 8000.0,
                                        "source": "ball_mill.liggghts:42"}
    assert len(d["contacts"]) == 5 and len(d["liggghts_hertz"]) == 2 and d["immobile_classes"] == []
    text = format_check(mill_check)
    assert text.splitlines()[0].startswith("demdt check")
    assert "OK:" in text and "2^0.4" in text and "#2 + wall type 2" in text


def test_script_without_particles(tmp_path):
    from demdt.liggghts import ScriptError

    lines = [line for line in (CASES / "uniform_min_1e-5.in").read_text().splitlines()
             if not line.startswith(("fix pts1", "fix pdd1", "fix ins"))]
    path = tmp_path / "in.empty"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ScriptError, match="creates no particles"):
        check_script(path)


def test_cli_check(tmp_path, capsys):
    from demdt.cli import main

    assert main(["check", str(EXAMPLES / "drop_test.liggghts"), "--velocity", "1..3", "--target-error", "5%"]) == 0
    out = capsys.readouterr().out
    assert "OK:" in out and "speeds 1-3 m/s" in out
    assert main(["check", str(EXAMPLES / "hopper_glass_beads.liggghts"), "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "too-large"
    assert main(["check", str(EXAMPLES / "hopper_glass_beads.liggghts"), "--var", "rho", "2400",
                 "--velocity", "1", "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert [c["density_kg_m3"] for c in d["particle_classes"]] == [2400.0, 2400.0]
    text = (CASES / "uniform_min_1e-5.in").read_text().replace("timestep 1e-5", "timestep ${dt}")
    bad = tmp_path / "in.bad"
    bad.write_text(text)
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "in.bad:" in err and "dt" in err and len(err.strip().splitlines()) == 1
    assert main(["check", str(bad), "--var", "dt", "1e-7", "--velocity", "1", "--json"]) == 0
    capsys.readouterr()
    assert main(["check", str(EXAMPLES / "drop_test.liggghts"), "--velocity", "fast"]) == 2
    assert "--velocity" in capsys.readouterr().err
    assert main(["check", str(EXAMPLES / "drop_test.liggghts"), "--target-error", "5"]) == 2
