"""Tests for the LIGGGHTS input-script reader behind `demdt check` (demdt.liggghts)."""

from __future__ import annotations

import math
import time

import pytest

from demdt import DemdtInputError, Material
from demdt.liggghts import (
    Location, ParticleClass, ScriptError, Tangential, WallSpec, evaluate_formula,
    parse_script, parse_text,
)
from reader_helpers import (  # noqa: F401  (no_hang is an autouse fixture)
    BASE, BASE_LINES, EXAMPLES, classes, expect_error, no_hang, parse_lines, walls, write,
)


# ---------------------------------------------------------------------------------------
# the example scripts, value by value

def test_ball_mill_example():
    s = parse_script(EXAMPLES / "ball_mill.liggghts")
    assert s.units == "si"
    assert s.atom_style == "granular"
    assert s.timestep_s == 5e-6
    assert s.timestep_source.line == 31
    assert s.model == "hertz-mindlin"
    assert s.limit_force is True
    assert s.characteristic_velocity is None
    assert s.n_atom_types == 2
    assert s.integrator == "velocity-verlet"
    assert s.materials == {
        1: Material(density=8000.0, youngs_modulus=2.1e11, poisson_ratio=0.3, restitution=0.75, name="type 1",
                    friction=0.3),
        2: Material(density=1.0, youngs_modulus=2.0e11, poisson_ratio=0.3, restitution=0.70, name="type 2 (wall)",
                    friction=0.4),
    }
    assert s.restitution_matrix == ((0.75, 0.70), (0.70, 0.70))
    assert [s.runs[0].friction(a, b) for a, b in ((1, 1), (1, 2), (2, 1), (2, 2))] == [0.3, 0.4, 0.4, 0.4]
    assert s.restitution(1, 2) == 0.70
    assert classes(s) == [(1, 0.020, 8000.0, 42), (1, 0.0125, 8000.0, 43)]
    assert walls(s) == [(2, "mesh:mill_shell.stl", 35), (2, "yplane", 38), (2, "yplane", 39)]
    assert s.wall_types == (2,)
    assert s.timestep_check.fraction_rayleigh == 0.2
    assert s.timestep_check.fraction_hertz == 0.2
    assert s.timestep_check.vmax == 6.0
    assert s.timestep_check.source_line.line == 51
    assert [p.name for p in s.source_files] == ["ball_mill.liggghts"]
    assert not any("'fix insert/pack'" in n for n in s.notes)      # the inserter is read
    assert any(n.startswith("line 56: fix rot move/mesh rotate: the mesh speed depends") for n in s.notes)
    assert s.notes[-1] == ("skipped 13 commands that do not affect the time step: atom_modify, boundary, newton, "
                           "communicate, neighbor, neigh_modify, "
                           "fix property/global coefficientRollingFriction, pair_coeff, fix gravity, compute, "
                           "thermo_style, thermo, dump")
    assert not any("skipped '" in n for n in s.notes)           # nothing unknown, no note per line
    assert [r.location.line for r in s.runs] == [62]
    speeds = sorted((f.location.line, f.value_m_s) for f in s.findings if f.kind == "speed")
    assert speeds == [(47, 1.0), (51, 6.0)]     # insert vel, check/timestep/gran vmax
    # understood commands leave no note
    assert not any("'variable'" in n or "'units'" in n or "'fix nve/sphere'" in n for n in s.notes)
    # material of one particle class carries the class's density
    assert s.material_for(s.particle_classes[1]).density == 8000.0


def test_hopper_example_with_variables_and_include():
    s = parse_script(EXAMPLES / "hopper_glass_beads.liggghts")
    assert s.units == "si"
    assert s.atom_style == "sphere"
    assert s.timestep_s == 2.0e-5
    assert s.model == "linear"
    assert s.limit_force is True
    assert s.characteristic_velocity == float(format(math.sqrt(2 * 9.81 * 0.2), ".15g"))
    assert s.materials[1] == Material(2500.0, 5.0e7, 0.25, 0.9, name="type 1", friction=0.4)
    assert s.materials[2] == Material(1.0, 1.0e8, 0.30, 0.8, name="type 2 (wall)", friction=0.5)
    assert s.restitution_matrix == ((0.9, 0.8), (0.8, 0.8))
    assert classes(s) == [(1, 0.0015, 2500.0, 39), (1, 0.001, 2500.0, 40)]
    assert walls(s) == [(2, "mesh:hopper.stl", 35), (2, "zplane", 37)]
    assert [p.name for p in s.source_files] == ["hopper_glass_beads.liggghts", "hopper_materials.liggghts"]
    assert s.runs[0].friction_matrix == ((0.4, 0.5), (0.5, 0.5))           # from the include
    assert not any("skipped '" in n for n in s.notes)
    assert s.timestep_check is None


def test_hopper_example_command_line_variable_overrides_index():
    s = parse_script(EXAMPLES / "hopper_glass_beads.liggghts", variables={"rho": "2450"})
    assert [c.density for c in s.particle_classes] == [2450.0, 2450.0]
    assert s.materials[1].density == 2450.0


def test_drop_test_example_create_atoms_and_set():
    s = parse_script(EXAMPLES / "drop_test.liggghts")
    assert s.timestep_s == 1e-7
    assert s.model == "hertz-mindlin"
    assert s.limit_force is False
    assert s.n_atom_types == 3
    # create_atoms order: type 2 first; set type 2 twice (diameter, then density)
    assert classes(s) == [(2, 0.0025, 2500.0, 28), (1, 0.003, 3950.0, 26)]
    assert walls(s) == [(3, "zplane", 32)]
    assert s.materials[1] == Material(3950.0, 3.7e11, 0.22, 0.85, name="type 1")
    assert s.materials[2] == Material(2500.0, 6.3e10, 0.20, 0.95, name="type 2")
    assert s.materials[3] == Material(1.0, 2.1e11, 0.30, 0.75, name="type 3 (wall)")
    assert s.restitution_matrix == ((0.85, 0.85, 0.80), (0.85, 0.95, 0.85), (0.80, 0.85, 0.75))
    assert s.restitution(1, 3) == 0.80
    assert [(f.location.line, f.value_m_s) for f in s.findings if f.kind == "speed"] == [(30, 3.0)]


def test_examples_all_parse():
    mains = [p for p in sorted(EXAMPLES.glob("*.liggghts")) if "materials" not in p.name]
    assert len(mains) >= 3
    for p in mains:
        assert parse_script(p).particle_classes


def test_inert_commands_summarised_unknown_ones_noted_per_line(tmp_path):
    lines = BASE_LINES[:4] + ["atom_modify map array", "neighbor 0.001 bin", "thermo 100", "thermo 200",
                              "frobnicate 1 2", "fix g all gravity 9.81 vector 0 0 -1",
                              "fix a all ave/time 1 1 1 c_x", "fix q all something/new 3",
                              "fix fr all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5",
                              "fix kk all property/global kAdhesion peratomtypepair 2 1 1 1 1"] + BASE_LINES[4:]
    s = parse_lines(tmp_path, lines)
    per_line = [n for n in s.notes if "skipped '" in n]
    unknown = "unknown to demdt: check that it changes no size, stiffness, speed or step"
    assert per_line == [f"line 9: skipped 'frobnicate' ({unknown})", f"line 12: skipped 'fix something/new' ({unknown})",
                        "line 14: skipped 'fix property/global kAdhesion' (a property demdt does not use)"]
    assert s.notes[-1] == ("skipped 6 commands that do not affect the time step: atom_modify, neighbor, thermo, "
                           "fix gravity, fix ave/time")
    s = parse_lines(tmp_path, BASE_LINES + ["print hello"])
    assert s.notes[-1] == "skipped 1 command that does not affect the time step: print"


def test_result_types_are_frozen_and_tuples(tmp_path):
    s = parse_text(BASE, tmp_path / "in.base")
    with pytest.raises(Exception):
        s.timestep_s = 1.0
    c = s.particle_classes[0]
    assert isinstance(c, ParticleClass) and isinstance(c, tuple)
    atom_type, radius, density, src, origin, size_note = c
    assert (atom_type, radius, density, src.line) == (1, 0.02, 8000.0, 10)
    assert (origin, size_note) == ("template", "")
    assert s.runs[0].moves(c)
    assert isinstance(s.walls[0], WallSpec)
    assert s.walls[0] == (2, "zplane", Location(tmp_path / "in.base", 12), "hertz-mindlin", False, "w", None,
                          Tangential("history"))
    assert isinstance(s.runs, tuple) and isinstance(s.findings, tuple)
    assert str(src) == "in.base:10"


# ---------------------------------------------------------------------------------------
# line handling: comments, continuation, quotes

def test_comments_continuation_and_quotes(tmp_path):
    lines = list(BASE_LINES)
    lines[4] = "variable z index 1 & # a comment after '&' means no continuation"
    lines.insert(5, "fix m1 all property/global youngsModulus &")
    lines.insert(6, "    peratomtype 2.1e11 &")
    lines.insert(7, "    2.0e11   # trailing comment")
    lines.insert(8, "print 'a # inside quotes is not a comment ${nothing}'")
    s = parse_lines(tmp_path, lines)
    assert s.materials[1].youngs_modulus == 2.1e11
    assert s.materials[2].youngs_modulus == 2.0e11


def test_continuation_in_fix_line_reports_first_line(tmp_path):
    lines = list(BASE_LINES)
    lines[9] = "fix pts1 all particletemplate/sphere 15485863 atom_type 1 &"
    lines.insert(10, "  density constant 8000 radius constant abc")
    err = expect_error(tmp_path, "\n".join(lines), "radius", "'abc'", line=10)
    assert err.line == 10


def test_quoted_formula_with_spaces(tmp_path):
    lines = ['variable r equal "0.01 * 2"'] + BASE_LINES
    lines[10] = lines[10].replace("radius constant 0.02", "radius constant ${r}")
    s = parse_lines(tmp_path, lines)
    assert s.particle_classes[0].radius == 0.02


def test_unbalanced_quote_is_an_error(tmp_path):
    expect_error(tmp_path, BASE + 'print "unterminated\n', "unbalanced quotes", line=14)


# ---------------------------------------------------------------------------------------
# variables

def test_variable_styles_and_substitution(tmp_path):
    pre = [
        "variable a index 0.5 0.7",          # first value is used
        "variable a index 9.9",              # index variables are not redefined
        "variable s string 1.0",
        "variable s string 2.0",             # string variables are
        "variable n loop 3 10 pad",
        "variable d equal 2*v_a/100",        # evaluated when used
        "variable a2 equal -2^2",            # unary minus binds tighter: 4
        "variable p equal 2^3^2",            # left-associative: 64
        "variable q equal sqrt(16)+PI-PI+abs(-1)+floor(2.7)+ceil(0.2)+round(2.5)",  # 4+1+2+1+3 = 11
        "variable c equal (1<2)&&(2>=2)||!1",
    ]
    lines = pre + BASE_LINES
    k = len(pre)
    lines[k + 8] = "timestep $(v_d/1000)"                              # 0.01/1000
    lines[k + 9] = ("fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant "
                    "${p}00 radius constant ${d}")
    lines.append("variable check1 equal v_a2*1000+v_q*10+v_c+v_s")    # 4000+110+1+2
    lines.append("fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant ${check1} "
                 "radius constant 0.0$n")
    lines.append("fix pdd2 all particledistribution/discrete 32452843 1 pts2 1.0")
    s = parse_lines(tmp_path, lines)
    assert s.timestep_s == 1e-5
    assert classes(s)[0][1:3] == (0.01, 6400.0)
    assert classes(s)[1][1:3] == (0.003, 4113.0)   # $n is the single-char variable n = "03"


def test_equal_variable_is_lazy(tmp_path):
    lines = ["variable r equal v_x/2", "variable x equal 0.04"] + BASE_LINES
    lines[11] = lines[11].replace("radius constant 0.02", "radius constant ${r}")
    s = parse_lines(tmp_path, lines)
    assert s.particle_classes[0].radius == 0.02


def test_equal_variable_redefined_and_substituted_at_use(tmp_path):
    lines = BASE_LINES + ["variable dt equal 1e-6", "variable dt equal 2e-6", "timestep ${dt}"]
    s = parse_lines(tmp_path, lines)
    assert s.timestep_s == 1e-5   # the largest of 1e-5 and 2e-6
    assert any("several time steps" in n for n in s.notes)


def test_dollar_in_quotes_is_not_substituted(tmp_path):
    s = parse_lines(tmp_path, BASE_LINES + ['print "${undefined} $x"', "print '$(1/0)'"])
    assert s.timestep_s == 1e-5


def test_variable_delete_and_redefine(tmp_path):
    lines = ["variable r index 0.05", "variable r delete", "variable r index 0.02"] + BASE_LINES
    lines[12] = lines[12].replace("radius constant 0.02", "radius constant ${r}")
    assert parse_lines(tmp_path, lines).particle_classes[0].radius == 0.02


def test_set_accepts_v_name(tmp_path):
    lines = BASE_LINES[:9] + ["variable dd equal 0.004", "create_atoms 1 single 0 0 0",
                              "set type 1 diameter v_dd density 2500", "fix integr all nve/sphere"]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.002, 2500.0, 12)]


@pytest.mark.parametrize("formula,value", [
    ("1+2*3", 7.0), ("(1+2)*3", 9.0), ("2^10", 1024.0), ("-2^2", 4.0), ("2^3^2", 64.0),
    ("10%4", 2.0), ("7/2", 3.5), ("1e-3*2", 0.002), (".5+.5", 1.0), ("sqrt(2)^2", 2.0000000000000004),
    ("atan2(1,1)*4", math.pi), ("exp(ln(3))", 3.0000000000000004), ("log(1000)", 3.0),
    ("1==1", 1.0), ("1!=1", 0.0), ("!0", 1.0), ("--3", 3.0), ("2*-3", -6.0), ("PI", math.pi),
    ("v_a*v_b", 6.0), ("round(-2.5)", -2.0),
])
def test_evaluate_formula(formula, value):
    assert evaluate_formula(formula, {"a": 2, "b": "1+2"}) == value


@pytest.mark.parametrize("formula", [
    "1/0", "2^0", "sqrt(-1)", "ln(0)", "log(-1)", "asin(2)", "(1", "1)", "1+", "*2", "+1",
    "2 3", "vol", "c_temp", "f_ave", "v_missing", "v_self", "random(1,2,3)", "atan2(1)",
    "sqrt(1,2)", "foo(1)", "1..2", "10^400", "exp(1000)", "1e400", "1 $ 2", "2PI", "",
    "(" * 500 + "1" + ")" * 500, "-" * 5000 + "1", "(" * 101 + "1" + ")" * 101, "1=2", "1&2", "1|2", "v_a[1]", "(-1)^0.5",
])
def test_evaluate_formula_errors(formula):
    with pytest.raises(DemdtInputError):
        evaluate_formula(formula, {"self": "v_self+1", "a": 1.0})


# ---------------------------------------------------------------------------------------
# include

def test_include_relative_to_script_folder_and_nested(tmp_path):
    write(tmp_path, "inc/materials.in", "include inc/poisson.in\n"
          "fix m1 all property/global youngsModulus peratomtype 2.1e11 2.0e11\n")
    write(tmp_path, "inc/poisson.in", "fix m2 all property/global poissonsRatio peratomtype 0.3 0.25\n")
    lines = [l for l in BASE_LINES if "youngsModulus" not in l and "poissonsRatio" not in l]
    lines.insert(4, "include inc/materials.in")
    main = write(tmp_path, "in.main", "\n".join(lines) + "\n")
    s = parse_script(main)
    assert s.materials[2].poisson_ratio == 0.25
    assert [p.name for p in s.source_files] == ["in.main", "materials.in", "poisson.in"]


def test_include_relative_to_including_file(tmp_path):
    write(tmp_path, "inc/materials.in", "include poisson.in\n"
          "fix m1 all property/global youngsModulus peratomtype 2.1e11 2.0e11\n")
    write(tmp_path, "inc/poisson.in", "fix m2 all property/global poissonsRatio peratomtype 0.3 0.25\n")
    lines = [l for l in BASE_LINES if "youngsModulus" not in l and "poissonsRatio" not in l]
    lines.insert(4, "include inc/materials.in")
    s = parse_script(write(tmp_path, "in.main", "\n".join(lines) + "\n"))
    assert s.materials[1].youngs_modulus == 2.1e11


def test_include_same_file_twice_is_fine(tmp_path):
    write(tmp_path, "common.in", "variable z index 1\n")
    s = parse_script(write(tmp_path, "in.main", "include common.in\ninclude common.in\n" + BASE))
    assert len(s.source_files) == 2


def test_include_errors_in_included_file_name_that_file(tmp_path):
    write(tmp_path, "mat.in", "\n\nfix m1 all property/global youngsModulus peratomtype 2.1e11 abc\n")
    lines = list(BASE_LINES)
    lines[4] = "include mat.in"
    path = write(tmp_path, "in.main", "\n".join(lines) + "\n")
    with pytest.raises(ScriptError) as info:
        parse_script(path)
    assert "mat.in:3:" in str(info.value)
    assert info.value.line == 3


def test_include_self_cycle(tmp_path):
    expect_error(tmp_path, "units si\ninclude in.bad\n", "include cycle", line=2)


def test_include_two_file_cycle(tmp_path):
    write(tmp_path, "b.in", "\ninclude in.bad\n")
    path = write(tmp_path, "in.bad", "units si\ninclude b.in\n")
    with pytest.raises(ScriptError) as info:
        parse_script(path)
    assert "b.in:2:" in str(info.value) and "include cycle" in str(info.value)
    assert "in.bad -> b.in -> in.bad" in str(info.value)


def test_include_missing_file(tmp_path):
    expect_error(tmp_path, "units si\n\ninclude nowhere.in\n", "cannot open include file", "nowhere.in", line=3)


def test_include_explosion_is_bounded(tmp_path, monkeypatch):
    # 2^20 includes of a one-line file would take very long; the reader stops reading at the
    # bound (it would end, so this is not bad input: an "unsupported" finding)
    from demdt.liggghts import core

    monkeypatch.setattr(core, "MAX_COMMANDS", 100_000)
    for k in range(20):
        write(tmp_path, f"f{k}.in", f"include f{k + 1}.in\ninclude f{k + 1}.in\n")
    write(tmp_path, "f20.in", "variable z index 1\n")
    t0 = time.perf_counter()
    s = parse_script(write(tmp_path, "in.main", BASE + "include f0.in\n"))
    assert time.perf_counter() - t0 < 30
    (f,) = [f for f in s.findings if f.kind == "unsupported"]
    assert f.message.startswith("the script goes on past 100000 commands executed")


def test_string_doubling_is_bounded(tmp_path):
    text = "variable a string xx\n" + "variable a string ${a}${a}\n" * 40
    expect_error(tmp_path, text, "longer than")


# ---------------------------------------------------------------------------------------
# models, walls, particles

def test_old_liggghts2_syntax(tmp_path):
    lines = list(BASE_LINES)
    lines[7] = "pair_style gran/hertz/history 1 0"
    lines[11] = "fix w all wall/gran/hertz/history primitive type 2 zplane 0.0"
    s = parse_lines(tmp_path, lines)
    assert s.model == "hertz-mindlin"
    assert walls(s) == [(2, "zplane", 12)]
    assert any("old LIGGGHTS 1.x flags" in n for n in s.notes)
    lines[7] = "pair_style gran/hooke/history"
    lines[11] = "fix w all wall/gran/hooke/history type 2 zplane 0.0"
    lines.append("fix m5 all property/global characteristicVelocity scalar 1.5")
    s = parse_lines(tmp_path, lines)
    assert (s.model, s.characteristic_velocity) == ("linear", 1.5)


def test_cylinder_wall_and_mesh_without_type(tmp_path):
    lines = list(BASE_LINES)
    lines[11] = "fix w all wall/gran model hertz tangential history primitive type 2 zcylinder 0.1 0 0 shear z 1.0"
    lines.append("fix cad all mesh/surface file parts/drum.stl scale 0.001")
    lines.append("fix w2 all wall/gran model hertz tangential history mesh n_meshes 1 meshes cad")
    s = parse_lines(tmp_path, lines)
    assert walls(s) == [(2, "zcylinder", 12), (1, "mesh:drum.stl", 14)]
    assert any("uses material type 1" in n for n in s.notes)
    assert [(f.kind, f.value_m_s) for f in s.findings if f.kind == "speed"] == [("speed", 1.0)]  # shear


def test_hooke_needs_characteristic_velocity(tmp_path):
    lines = list(BASE_LINES)
    lines[7] = "pair_style gran model hooke tangential history"
    lines[11] = lines[11].replace("hertz", "hooke")
    expect_error(tmp_path, "\n".join(lines), "characteristicVelocity")


def test_wall_model_may_differ_from_pair(tmp_path):
    """LIGGGHTS gives each wall its own contact model (src/fix_wall_gran.cpp): accepted."""
    lines = list(BASE_LINES)
    lines[11] = lines[11].replace("hertz", "hooke")
    expect_error(tmp_path, "\n".join(lines), "characteristicVelocity", "model hooke needs it")
    s = parse_lines(tmp_path, lines + ["fix cv all property/global characteristicVelocity scalar 2.0"])
    assert s.model == "hertz-mindlin"
    assert [(w.model, w.limit_force) for w in s.walls] == [("linear", False)]


@pytest.mark.parametrize("style,message", [
    ("gran model hooke/stiffness", "needs 'fix property/global kn peratomtypepair N ...'"),
    ("gran model hooke/stiffness absolute_damping yes", "absolute_damping must be 'on' or 'off'"),
    ("gran model jkr", "unknown granular model"),
    ("gran/hertz/history/stiffness", "the LIGGGHTS 1.x-2.x form, which LIGGGHTS 3.8 does not know"),
    ("hybrid gran model hertz tangential history", "not supported"),
    ("lj/cut 2.5", "not a LIGGGHTS granular pair style"),
    ("gran model hertz limitForce yes", "limitForce must be 'on' or 'off'"),
    ("gran model hertz limitForce", "needs a value"),
    ("gran tangential history model hertz", "out of order"),
])
def test_bad_pair_styles(tmp_path, style, message):
    lines = list(BASE_LINES)
    lines[7] = "pair_style " + style
    expect_error(tmp_path, "\n".join(lines), message, line=8)


def test_limit_force_and_models(tmp_path):
    lines = list(BASE_LINES)
    lines[7] = "pair_style gran model hertz tangential history cohesion sjkr limitForce on viscous stokes"
    s = parse_lines(tmp_path, lines)
    assert s.limit_force is True
    assert any("cohesion sjkr is ignored" in n for n in s.notes)
    assert any("viscous stokes" in n for n in s.notes)


def test_radius_distribution_forms_record_the_smallest(tmp_path):
    lines = list(BASE_LINES)
    lines[9] = ("fix pts1 all particletemplate/sphere 15485863 atom_type 1 density gaussian 8000 100 "
                "radius gaussian number 0.02 0.002")
    lines[10] = "fix pdd1 all particledistribution/discrete 32452843 2 pts1 0.5 pts2 0.5"
    lines.insert(10, "fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant 2500 "
                     "radius uniform number 0.001 0.003")
    s = parse_lines(tmp_path, lines)
    # gaussian: mu - 3 sigma (LIGGGHTS truncates there); uniform: the lower bound
    assert classes(s) == [(1, pytest.approx(0.014), pytest.approx(7700.0), 10), (1, 0.001, 2500.0, 11)]
    assert "radius uniform 0.001..0.003: the smallest, 0.001, is checked" == s.particle_classes[1].size_note
    assert "mu - 3 sigma = 0.014" in s.particle_classes[0].size_note
    assert "mu - 3 sigma = 7700" in s.particle_classes[0].size_note
    refused = [f.message for f in s.findings if f.kind == "liggghts-refuses" and "accepts only" in f.message]
    assert len(refused) == 3 and all("accepts only" in m for m in refused)


def test_templates_without_distribution_and_unused_template(tmp_path):
    lines = [l for l in BASE_LINES if "pdd1" not in l]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.02, 8000.0, 10)]
    lines = BASE_LINES + ["fix pts9 all particletemplate/sphere 15485867 atom_type 1 density constant 1 radius constant 1"]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.02, 8000.0, 10)]
    assert any("pts9 is not used" in n for n in s.notes)


def test_duplicate_classes_are_merged(tmp_path):
    lines = BASE_LINES + [
        "fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant 8000 radius constant 0.02",
        "fix pdd2 all particledistribution/discrete 32452843 1 pts2 1.0"]
    assert classes(parse_lines(tmp_path, lines)) == [(1, 0.02, 8000.0, 10)]


def test_unfix_and_replace(tmp_path):
    lines = BASE_LINES + [
        "unfix m1",
        "fix m1b all property/global youngsModulus peratomtype 1e9 1e9",
        "fix w all wall/gran model hertz tangential history primitive type 2 xplane 1.0",  # replaces w
    ]
    s = parse_lines(tmp_path, lines)
    assert s.materials[1].youngs_modulus == 1e9
    assert walls(s) == [(2, "xplane", 16)]


def test_set_group_region_and_atom(tmp_path):
    lines = BASE_LINES[:9] + [
        "fix integr all nve/sphere",
        "create_atoms 1 single 0 0 0",                 # id 1
        "create_atoms 2 single 0 0 0.1",               # id 2
        "set atom 1 diameter 0.01 density 7800",       # exact: atom 1 is the type-1 atom
        "group big type 2",
        "set group big diameter 0.03 density 2500",
        "region half block -1 1 -1 1 0 1 units box",
        "set region half diameter 0.002",              # unknown subset: extra classes
    ]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.005, 7800.0, 13), (2, 0.015, 2500.0, 15),
                          (1, 0.001, 7800.0, 17), (2, 0.001, 2500.0, 17)]
    assert any("cannot tell which atoms" in n for n in s.notes)


def test_set_mass_gives_density(tmp_path):
    lines = BASE_LINES[:9] + ["fix integr all nve/sphere", "create_atoms 1 single 0 0 0",
                              f"set type 1 diameter 0.02 mass {4 / 3 * math.pi * 0.01**3 * 5000!r}"]
    s = parse_lines(tmp_path, lines)
    assert s.particle_classes[0].radius == 0.01
    assert s.particle_classes[0].density == pytest.approx(5000.0, rel=1e-12)


def test_create_atoms_keeps_defaults_with_note(tmp_path):
    lines = BASE_LINES[:9] + ["fix integr all nve/sphere", "create_atoms 1 single 0 0 0"]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.5, 1.0, 11)]
    assert any("default diameter 1 and density 1" in n for n in s.notes)


def test_read_data_then_set_type(tmp_path):
    lines = ["units si", "atom_style sphere", "read_data particles.data",
             BASE_LINES[4], BASE_LINES[5], BASE_LINES[6], BASE_LINES[7], BASE_LINES[8],
             "set type 1 diameter 0.004 density 2600", "fix integr all nve/sphere"]
    s = parse_lines(tmp_path, lines)
    assert classes(s) == [(1, 0.002, 2600.0, 9)]
    assert s.n_atom_types is None
    assert any("demdt does not read data files" in n for n in s.notes)


def test_cgs_units_are_converted(tmp_path):
    lines = list(BASE_LINES)
    lines[0] = "units cgs"
    lines[4] = "fix m1 all property/global youngsModulus peratomtype 2.1e12 2.0e12"  # barye
    lines[9] = ("fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant 8 "
                "radius constant 2")                                                  # g/cm^3, cm
    s = parse_lines(tmp_path, lines)
    assert s.units == "cgs"
    assert s.particle_classes[0].radius == pytest.approx(0.02)
    assert s.particle_classes[0].density == pytest.approx(8000.0)
    assert s.materials[1].youngs_modulus == pytest.approx(2.1e11)
    assert any("units cgs" in n for n in s.notes)


@pytest.mark.parametrize("units", ["lj", "metal", "real", "micro", "nano", "electron"])
def test_other_units_rejected(tmp_path, units):
    lines = list(BASE_LINES)
    lines[0] = f"units {units}"
    expect_error(tmp_path, "\n".join(lines), f"units {units} is not supported", line=1)


def test_missing_units(tmp_path):
    expect_error(tmp_path, "\n".join(BASE_LINES[1:]), "no 'units' command")


def test_default_timestep_noted(tmp_path):
    s = parse_lines(tmp_path, [l for l in BASE_LINES if not l.startswith("timestep")])
    assert s.timestep_s == 1e-8
    assert s.timestep_source is None
    assert any("default 1e-08 s" in n for n in s.notes)


def test_check_timestep_gran_forms(tmp_path):
    s = parse_lines(tmp_path, BASE_LINES + ["fix ts all check/timestep/gran 1000 0.1 0.15"])
    assert s.timestep_check[:3] == (0.1, 0.15, 0.0)
    s = parse_lines(tmp_path, BASE_LINES + ["fix ts all check/timestep/gran check_every_time 10 0.2 0.3 warn no vmax 4"])
    assert s.timestep_check[:3] == (0.2, 0.3, 4.0)


def test_dt_reset_is_noted(tmp_path):
    s = parse_lines(tmp_path, BASE_LINES + ["fix adapt all dt/reset 1 NULL 1e-4 0.001"])
    assert any("'fix dt/reset' (it changes the step during the run" in n for n in s.notes)


def test_quit_stops_reading(tmp_path):
    s = parse_lines(tmp_path, BASE_LINES + ["quit", "this is not a command at all $$$ ${undefined}"])
    assert any("'quit'" in n for n in s.notes)


def test_never_runs_shell_or_jump(tmp_path):
    marker = tmp_path / "should_not_exist"
    s = parse_lines(tmp_path, BASE_LINES + [f"shell touch {marker}", "label loop", "jump SELF end",
                                            "label end"])
    assert not marker.exists()
    assert any("never runs shell commands" in n for n in s.notes)
    # a jump that loops forever (LIGGGHTS would too) ends with a clear error, not a hang
    expect_error(tmp_path, BASE + "label loop\njump SELF loop\n", "this jump loops forever")


def test_missing_material_for_used_type(tmp_path):
    lines = list(BASE_LINES)
    lines[11] = "fix w all wall/gran model hertz tangential history primitive type 3 zplane 0.0"
    expect_error(tmp_path, "\n".join(lines), "wall type 3 exceeds the 2 atom type(s)", line=12)
    lines = list(BASE_LINES)
    lines[3] = "create_box 3 reg"
    expect_error(tmp_path, "\n".join(lines), "youngsModulus gives 2 value(s)", line=5)
    lines = [l for l in BASE_LINES if "poissonsRatio" not in l]
    expect_error(tmp_path, "\n".join(lines), "no 'fix property/global poissonsRatio'")


def test_invalid_material_values(tmp_path):
    lines = list(BASE_LINES)
    lines[5] = "fix m2 all property/global poissonsRatio peratomtype 0.7 0.25"
    expect_error(tmp_path, "\n".join(lines), "atom type 1", "poisson_ratio", line=6)
    lines = list(BASE_LINES)
    lines[6] = "fix m3 all property/global coefficientRestitution peratomtypepair 2 1.5 0.7 0.7 0.6"
    expect_error(tmp_path, "\n".join(lines), "must lie in (0, 1]", line=7)
    lines[6] = "fix m3 all property/global coefficientRestitution peratomtypepair 2 0.75 0.7 0.6 0.6"
    expect_error(tmp_path, "\n".join(lines), "must be symmetric", line=7)


def test_error_is_a_demdt_input_error_with_location(tmp_path):
    lines = list(BASE_LINES)
    lines[8] = "timestep fast"
    err = expect_error(tmp_path, "\n".join(lines), "timestep", "'fast'", line=9)
    assert isinstance(err, ScriptError) and isinstance(err, ValueError)
    assert err.line == 9 and err.path.name == "in.bad"
    assert err.value == "fast"


def test_unreadable_script(tmp_path):
    with pytest.raises(ScriptError, match="cannot read the script"):
        parse_script(tmp_path / "does-not-exist.in")
    p = tmp_path / "bin.in"
    p.write_bytes(b"units si\n\x00\x01\x02")
    with pytest.raises(ScriptError, match="binary"):
        parse_script(p)
    # LIGGGHTS reads bytes: a Latin-1 comment is accepted (decoded as Latin-1)
    p.write_bytes(BASE.encode() + "# Kugelmühle, Durchmesser 2 µm\n".encode("latin-1"))
    assert parse_script(p).particle_classes


# ---------------------------------------------------------------------------------------
# fuzz: systematically broken scripts must all give a DemdtInputError

# lines of BASE (by index) whose every proper prefix is invalid, and the prefix lengths to try
STRICT_PREFIX = {0: None, 3: None, 4: None, 5: None, 6: None, 8: None, 9: None, 10: None,
                 11: None, 7: [1, 3, 5]}
# lines whose removal makes the script invalid
ESSENTIAL = [0, 2, 3, 4, 5, 6, 7, 9]
BAD_NUMBERS = ["abc", "1.2.3", "nan", "inf", "0x10", "1e", "--1", "1,5", "1e999", "${undefined}",
               "$u", "$(v_nope*2)", "$(1/0)"]
# (line index, token index) of numbers that must be numbers
NUMERIC_TOKENS = [(3, 1), (4, 6), (4, 7), (5, 6), (5, 7), (6, 6), (6, 7), (6, 8), (6, 9), (6, 10),
                  (8, 1), (9, 4), (9, 6), (9, 9), (9, 12), (10, 4), (10, 5), (10, 7), (11, 10),
                  (11, 12)]
# out-of-range values that are numbers but still wrong
BAD_VALUES = [(3, 1, "0"), (4, 6, "-2e11"), (4, 6, "0"), (5, 6, "0.6"), (5, 6, "-1.5"), (6, 7, "0"),
              (6, 7, "1.01"), (6, 6, "3"), (6, 6, "0"), (6, 6, "1.5"), (8, 1, "0"), (8, 1, "-1e-5"),
              (9, 4, "0"), (9, 6, "0"), (9, 6, "3"), (9, 9, "-8000"), (9, 9, "0"), (9, 12, "0"),
              (9, 12, "-0.02"), (10, 5, "0"), (10, 5, "2"), (10, 7, "-1"), (11, 10, "0"), (11, 10, "5"),
              (10, 4, "-3"), (6, 8, "0.71"), (6, 9, "0.71"), (4, 7, "-1"), (5, 7, "0.51")]


def _mutations():
    base = [l.split() for l in BASE_LINES]

    def render(lines):
        return "\n".join(" ".join(t) if isinstance(t, list) else t for t in lines) + "\n"

    cases: list[tuple[str, str]] = []
    for i, lengths in STRICT_PREFIX.items():
        toks = base[i]
        for n in (lengths or range(len(toks))):
            lines = [list(t) for t in base]
            lines[i] = toks[:n]
            if n == 0:
                lines[i] = ["pair_style"] if i == 7 else toks[:1]
            cases.append((f"truncate line {i + 1} to {n} words", render(lines)))
    for i in ESSENTIAL:
        lines = [t for k, t in enumerate(base) if k != i]
        cases.append((f"drop line {i + 1}", render(lines)))
    for i, j in NUMERIC_TOKENS:
        for bad in BAD_NUMBERS:
            lines = [list(t) for t in base]
            lines[i][j] = bad
            cases.append((f"line {i + 1} word {j + 1} = {bad!r}", render(lines)))
    for i, j, bad in BAD_VALUES:
        lines = [list(t) for t in base]
        lines[i][j] = bad
        cases.append((f"line {i + 1} word {j + 1} = {bad!r}", render(lines)))
    for i, first in ((4, 0), (5, 0), (6, 0), (9, 0), (10, 4)):   # swap adjacent words unless both
        toks = base[i]                                             # are numbers (an unknown command
        for j in range(first, len(toks) - 1):                      # or fix style is only noted)
            if toks[j] == toks[j + 1] or (_num(toks[j]) and _num(toks[j + 1])):
                continue
            lines = [list(t) for t in base]
            lines[i][j], lines[i][j + 1] = lines[i][j + 1], lines[i][j]
            cases.append((f"swap words {j + 1},{j + 2} of line {i + 1}", render(lines)))
    for i, j in [(4, 2), (4, 3), (9, 3), (10, 2), (11, 3), (9, 7), (11, 8)]:   # name/style typos
        lines = [list(t) for t in base]
        lines[i][j] = lines[i][j] + "x"
        cases.append((f"typo in line {i + 1} word {j + 1}", render(lines)))
    # misplaced commands (LIGGGHTS ordering rules)
    lines = [list(t) for t in base]
    lines.insert(3, lines.pop(4))                        # fix before create_box
    cases.append(("fix before create_box", render(lines)))
    lines = [list(t) for t in base] + [["units", "si"]]   # units after the box
    cases.append(("units after create_box", render(lines)))
    lines = [list(t) for t in base]
    lines.insert(10, ["fix", "pts1", "all", "nve/sphere"])  # replace a template by another style
    cases.append(("fix ID reused with another style", render(lines)))
    # broken lexical structure
    for extra in ['print "open', "print 'open", "variable x string ${open", "variable x equal $(1+",
                  "print $", "variable x equal", "variable 9-x index 1", "variable x blah 1",
                  "variable x equal 1 2", "unfix nothere", "include", "include a b",
                  "variable u loop 0", "set type 1 diameter", "set type 1 diameter 0",
                  "set type 1 colour 3", "create_atoms 1 single 0 0", "create_atoms 1 region nowhere",
                  "create_atoms 9 box", "create_box 2 reg", "group g type 0", "fix q nogroup nve/sphere",
                  "timestep 1e-5 2e-5", "dimension 2", "units", "pair_style", "region r delete",
                  "fix w2 all wall/gran model hertz tangential history mesh n_meshes 1 meshes nomesh",
                  "fix w2 all wall/gran model hertz tangential history mesh n_meshes 2 meshes w",
                  "fix w2 all wall/gran model hertz tangential history primitive type 1 zplane",
                  "fix w2 all wall/gran model hertz tangential history primitive type 1 plane 0",
                  "fix w2 all wall/gran model hertz primitive type 1 zplane 0 shear q 1",
                  "fix w2 all wall/gran/jkr primitive type 1 zplane 0",
                  "fix t2 all particletemplate/sphere 1 radius constant 1",
                  "fix t2 all particletemplate/sphere 1 density constant 1",
                  "fix t2 all particletemplate/sphere 1 density uniform 2 1 radius constant 1",
                  "fix t2 all particletemplate/sphere 1 density constant 1 radius constant 1 relative yes",
                  "fix d2 all particledistribution/discrete 1 1 nothere 1.0",
                  "fix d2 all particledistribution/discrete 1 1 integr 1.0",
                  "fix d2 all particledistribution/discrete 1 2 pts1 0.5",
                  "fix d2 all particledistribution/discrete 1 1 pts1 1.0 extra",
                  "fix p all property/global youngsModulus peratomtype 1e9",
                  "fix p all property/global thing blob 1",
                  "fix p all property/global thing matrix 2 1 2 3",
                  "fix p all property/global thing scalar 1 2",
                  "fix ts all check/timestep/gran 1000 0.1",
                  "fix ts all check/timestep/gran 1000 0.1 0.1 vmax",
                  "fix ts all check/timestep/gran 1000 0.1 0.1 colour red",
                  "variable a equal v_b", "variable b equal v_a", ]:
        lines = [list(t) for t in base] + [extra.split() if not extra.startswith(("print", "variable x string $",
                                                                                 "variable x equal $"))
                                           else extra]
        if extra in ("variable a equal v_b",):
            continue
        if extra == "variable b equal v_a":
            lines = [list(t) for t in base] + ["variable a equal v_b", "variable b equal v_a", "timestep ${a}"]
        cases.append((f"extra line {extra!r}", render(lines)))
    # undefined variables in each essential number
    for i, j in NUMERIC_TOKENS[:10]:
        lines = [list(t) for t in base]
        lines[i][j] = "${never_defined}"
        cases.append((f"undefined variable in line {i + 1} word {j + 1}", render(lines)))
    unique: dict[str, str] = {}
    for label, text in cases:
        unique.setdefault(text, label)
    return [(label, text) for text, label in unique.items()]


def _num(tok):
    try:
        float(tok)
        return True
    except ValueError:
        return False


MUTATIONS = _mutations()


def test_fuzz_has_enough_cases():
    assert len(MUTATIONS) >= 100
    assert len({label for label, _ in MUTATIONS}) == len(MUTATIONS)


@pytest.mark.parametrize("label,text", MUTATIONS, ids=[m[0] for m in MUTATIONS])
def test_fuzz_malformed_script_raises_input_error(tmp_path, label, text):
    path = write(tmp_path, "in.fuzz", text)
    t0 = time.perf_counter()
    try:
        parse_script(path)
    except DemdtInputError as err:
        assert "in.fuzz:" in str(err), str(err)
    else:
        pytest.fail(f"{label}: parsed without error")
    assert time.perf_counter() - t0 < 5


@pytest.mark.parametrize("kind", ["self", "pair", "triple", "missing", "dir", "nested-missing"])
def test_fuzz_include_cycles_and_missing(tmp_path, kind):
    if kind == "self":
        write(tmp_path, "in.fuzz", BASE + "include in.fuzz\n")
    elif kind == "pair":
        write(tmp_path, "a.in", "include in.fuzz\n")
        write(tmp_path, "in.fuzz", BASE + "include a.in\n")
    elif kind == "triple":
        write(tmp_path, "a.in", "include b.in\n")
        write(tmp_path, "b.in", "variable q index 1\ninclude a.in\n")
        write(tmp_path, "in.fuzz", "include a.in\n" + BASE)
    elif kind == "missing":
        write(tmp_path, "in.fuzz", BASE + "include missing.in\n")
    elif kind == "dir":
        (tmp_path / "adir").mkdir()
        write(tmp_path, "in.fuzz", BASE + "include adir\n")
    else:
        write(tmp_path, "a.in", "\n\ninclude gone.in\n")
        write(tmp_path, "in.fuzz", BASE + "include a.in\n")
    with pytest.raises(DemdtInputError) as info:
        parse_script(tmp_path / "in.fuzz")
    assert ".in" in str(info.value) or "in.fuzz" in str(info.value)


def test_fuzz_random_mutations_never_crash(tmp_path):
    """Random edits of the base script: either a ScriptSetup or a DemdtInputError, nothing else."""
    import random

    rng = random.Random(20240531)
    words = " ".join(BASE_LINES).split() + ["$", "${", "}", "&", "#", '"', "'", "$(", ")", "*", "v_x",
                                            "include", "variable", "x", "equal", "-", "1e309", "()"]
    path = tmp_path / "in.rand"
    outcomes = {"ok": 0, "error": 0}
    for _ in range(300):
        lines = [l.split() for l in BASE_LINES]
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(lines))
            op = rng.randrange(4)
            if op == 0 and lines[i]:
                del lines[i][rng.randrange(len(lines[i]))]
            elif op == 1:
                lines[i].insert(rng.randrange(len(lines[i]) + 1), rng.choice(words))
            elif op == 2 and len(lines[i]) > 1:
                a, b = rng.sample(range(len(lines[i])), 2)
                lines[i][a], lines[i][b] = lines[i][b], lines[i][a]
            else:
                lines.insert(rng.randrange(len(lines) + 1), rng.sample(words, rng.randint(1, 5)))
        path.write_text("\n".join(" ".join(l) for l in lines) + "\n")
        try:
            parse_script(path)
            outcomes["ok"] += 1
        except DemdtInputError as err:
            assert "in.rand:" in str(err)
            outcomes["error"] += 1
    assert outcomes["error"] > 50 and outcomes["ok"] > 5
