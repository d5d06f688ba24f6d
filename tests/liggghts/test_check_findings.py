"""What `demdt check` does with the reader's findings: unsupported features, particles of unknown
size, scripts LIGGGHTS refuses, speeds the script states (pattern scripts in scripts/check/)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from demdt.liggghts.check import check_script, format_check

SCRIPTS = Path(__file__).resolve().parent / "scripts" / "check"
QUICK = dict(velocities=(0.5, 2.0), speeds=3, phases=8)


def test_unsupported_feature_gives_incomplete_naming_it():
    r = check_script(SCRIPTS / "adapt_diameter.in", **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3
    assert len(r.incomplete) == 1 and "adapt_diameter.in:" in r.incomplete[0] and "diameter" in r.incomplete[0]
    assert r.message.startswith("no reliable verdict: ") and r.incomplete[0] in r.message
    # the contacts it knows are still checked and reported
    assert [c.status for c in r.contacts] == ["ok", "ok"]
    assert "INCOMPLETE:" in format_check(r)


def test_too_large_outranks_incomplete():
    r = check_script(SCRIPTS / "adapt_diameter_too_large.in", **QUICK)
    assert r.status == "too-large" and r.exit_code == 1
    assert r.incomplete                     # still listed


def test_unknown_particles_say_so_and_radius_density_give_a_verdict():
    r = check_script(SCRIPTS / "read_data.in", **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3 and not r.contacts
    assert "read_data" in r.message and "--radius" in r.message
    g = check_script(SCRIPTS / "read_data.in", radius=0.002, density=2500.0, **QUICK)
    assert g.status == "ok" and g.exit_code == 0
    assert [(c.radius, c.density) for c in g.particle_classes] == [(0.002, 2500.0)]
    assert [c.kind for c in g.contacts] == ["sphere-sphere", "sphere-wall"]
    assert any("--radius/--density" in w for w in g.warnings)
    small = check_script(SCRIPTS / "read_data.in", radius=0.0005, density=2500.0, **QUICK)
    assert small.status == "too-large"
    known = check_script(SCRIPTS / "insert_20ms.in", radius=0.0005, density=2500.0, **QUICK)
    assert [c.radius for c in known.particle_classes] == [0.002]
    assert any("--radius/--density not used" in w for w in known.warnings)


def test_cli_radius_and_density_with_units(capsys):
    from demdt.cli import main

    assert main(["check", str(SCRIPTS / "read_data.in"), "--velocity", "0.5..2"]) == 3
    assert "INCOMPLETE:" in capsys.readouterr().out
    code = main(["check", str(SCRIPTS / "read_data.in"), "--velocity", "0.5..2", "--radius", "2mm",
                 "--density", "2.5g/cm^3", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["particle_classes"][0]["radius_m"] == pytest.approx(0.002)
    assert d["particle_classes"][0]["density_kg_m3"] == pytest.approx(2500.0)
    assert main(["check", str(SCRIPTS / "read_data.in"), "--radius=-1mm", "--density", "2500"]) == 2
    assert "--radius" in capsys.readouterr().err


def test_particles_of_unknown_size_only_say_so_under_particle_classes(capsys):
    from demdt.cli import main

    assert main(["check", str(SCRIPTS / "read_data.in"), "--velocity", "0.5..2"]) == 3
    out = capsys.readouterr().out
    assert "  particle classes: none known (see the notes)\n" in out


@pytest.mark.parametrize("argv,prog,hint", [
    (["recommend", "--veloctiy", "2"], "demdt recommend", "--veloctiy 2 (did you mean --velocity?)"),
    (["check", "x.in", "--veloctiy", "2"], "demdt check", "--veloctiy 2 (did you mean --velocity?)"),
    (["check", "x.in", "--trget=1"], "demdt check", "--trget=1 (did you mean --target-error?)"),
])
def test_a_mistyped_flag_names_the_subcommand_and_the_closest_flag(capsys, argv, prog, hint):
    from demdt.cli import main

    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.count("\n") == 1
    assert err == f"{prog}: error: unrecognized argument {hint}; see `{prog} --help`\n"


@pytest.mark.parametrize("text", ["", "\n\n", "# just a comment\n", "  # indented comment\n\n# another\n"])
def test_an_empty_or_comment_only_script_says_it_is_empty(tmp_path, capsys, text):
    from demdt.cli import main

    path = tmp_path / "empty.in"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    assert capsys.readouterr().err == f"demdt check: error: {path}: the script is empty (no commands)\n"


def test_liggghts_refusal_is_a_warning_next_to_the_verdict():
    r = check_script(SCRIPTS / "stiff_no_hard_particles.in", **QUICK)
    assert any("LIGGGHTS 3.8 refuses" in w and "hard_particles" in w for w in r.warnings)
    text = format_check(r).splitlines()
    head = next(k for k, line in enumerate(text) if line.startswith(("OK:", "MARGINAL:", "TIME STEP")))
    assert "LIGGGHTS 3.8 refuses" in text[head + 1]


def test_stated_speed_raises_the_range_and_is_named():
    r = check_script(SCRIPTS / "insert_20ms.in", speeds=3, phases=8)
    assert r.velocity_range_m_s == (0.5, 20.0)
    assert "20 m/s" in r.velocity_note and "insert_20ms.in:" in r.velocity_note
    given = check_script(SCRIPTS / "insert_20ms.in", **QUICK)
    assert given.velocity_range_m_s == (0.5, 2.0) and "faster speeds" in given.velocity_note


# ---------------------------------------------------------------------------------------
# models with given stiffness: hooke/stiffness is checked, hertz/stiffness is unsupported

def test_hooke_stiffness_script_gets_a_verdict(tmp_path):
    # without a tangential model (LIGGGHTS' default: no tangential force) the contact is checked exactly
    text = (SCRIPTS / "hooke_stiffness.in").read_text().replace("hooke/stiffness tangential history",
                                                                "hooke/stiffness")
    (tmp_path / "off.in").write_text(text)
    r = check_script(tmp_path / "off.in", velocities=(0.5, 1.0), speeds=3, phases=8)
    assert r.status == "ok" and r.exit_code == 0
    sphere = next(c for c in r.contacts if c.kind == "sphere-sphere")
    assert sphere.law == "linear" and sphere.stiffness_n_m == 2000.0 and sphere.tangential == "off"
    assert "model hooke/stiffness, kn 2000 N/m" in format_check(r)


def test_hooke_stiffness_with_tangential_history_is_incomplete():
    # its tangential spring and dashpot are the script's kt and gammat, which demdt does not read: the
    # tangential-rotational stability limit is unknown; the normal motion is still checked
    r = check_script(SCRIPTS / "hooke_stiffness.in", velocities=(0.5, 1.0), speeds=3, phases=8)
    assert r.status == "incomplete" and r.exit_code == 3
    assert "model hooke/stiffness with tangential history" in r.message and "kt, gammat" in r.message
    sphere = next(c for c in r.contacts if c.kind == "sphere-sphere")
    assert sphere.status == "ok" and not sphere.tangential_spring
    wall = next(c for c in r.contacts if c.kind == "sphere-wall")
    assert wall.tangential_spring and "#1 type 1" in r.message and "wall" not in r.message.split("not checked")[0]


def test_hertz_stiffness_is_incomplete_not_bad_input(tmp_path):
    text = (SCRIPTS / "hooke_stiffness.in").read_text().replace(
        "model hooke/stiffness tangential history absolute_damping on", "model hertz/stiffness tangential history")
    text = text.replace("gamman_abs", "gamman").replace("gammat_abs", "gammat")
    (tmp_path / "hs.in").write_text(text)
    r = check_script(tmp_path / "hs.in", **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3
    assert "model hertz/stiffness" in r.message and "sqrt(overlap)" in r.message
    assert [c.kind for c in r.contacts] == ["sphere-wall"]       # its own contacts are not checked


def test_hooke_stiffness_without_materials_is_incomplete_not_bad_input(tmp_path):
    # LIGGGHTS runs it (tests/liggghts/test_reader_engine.py); demdt needs E, nu, e to build its pairs
    text = (SCRIPTS / "hooke_stiffness.in").read_text()
    text = text.replace("wall/gran model hertz", "wall/gran model hooke/stiffness")
    text = text.replace("zplane 0.0", "zplane 0.0 absolute_damping on")
    text = "\n".join(line for line in text.splitlines()
                     if not any(k in line for k in ("youngsModulus", "poissonsRatio", "coefficientRestitution")))
    (tmp_path / "nomat.in").write_text(text + "\n")
    r = check_script(tmp_path / "nomat.in", **QUICK)
    assert r.status == "incomplete" and r.exit_code == 3 and not r.contacts
    assert "without youngsModulus, poissonsRatio and coefficientRestitution" in r.message


def test_a_loop_too_long_to_follow_is_incomplete_naming_its_jump(tmp_path, monkeypatch, capsys):
    from demdt.cli import main
    from demdt.liggghts import core

    monkeypatch.setattr(core, "MAX_COMMANDS", 300)
    text = (SCRIPTS / "uniform_min_1e-5.in").read_text().replace("timestep 1e-5", "timestep 1e-6")
    text += "variable i loop 1000\nlabel a\nrun 1\nnext i\njump SELF a\n"
    (tmp_path / "long.in").write_text(text)
    assert main(["check", str(tmp_path / "long.in"), "--velocity", "0.5..2", "--speeds", "3", "--phases", "8"]) == 3
    out = capsys.readouterr().out
    jump = len(text.splitlines())
    assert out.startswith(f"demdt check {tmp_path / 'long.in'}") and "INCOMPLETE: no reliable verdict" in out
    assert f"the loop of line {jump} (its jump) goes on past 300 commands executed" in out
    # one that cannot end is bad input
    (tmp_path / "forever.in").write_text(text.replace("next i\n", ""))
    assert main(["check", str(tmp_path / "forever.in")]) == 2
    assert "this jump loops forever" in capsys.readouterr().err
