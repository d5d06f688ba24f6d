"""Real-engine adapters: demdt's velocity Verlet must reproduce LIGGGHTS and LAMMPS.

Engine runs (marker ``engine``) skip with an install hint when the engine is missing, but fail when
CI=true (tests/conftest.py). All runs of one engine in the agreement matrix go through one batch
(one engine process) to keep this file fast.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from demdt import Material, PAPER_STEEL, Pair
from demdt.errors import DemdtInputError
from demdt.engines import ENGINE_NAMES, available, get_engine
from demdt.engines import validate as V
from demdt.engines import validation
from demdt.engines.base import Engine, EngineResult, EngineTraits, estimate_contact_time, make_setup
from demdt.engines.reports import ValidationRow
from demdt.laws import linear

GLASS = Material(density=2500.0, youngs_modulus=63e9, poisson_ratio=0.22, restitution=0.9, name="glass")
AGREEMENT = 1e-9
FRACTIONS = (0.1, 0.02, 0.002)          # dt = t_c/10 ... t_c/500
VELOCITY = 0.5


def pairs():
    return {
        "spheres": Pair.spheres(PAPER_STEEL, 0.03, GLASS, 0.02, restitution=0.8),
        "wall": Pair.sphere_wall(PAPER_STEEL, 0.03, GLASS, restitution=0.7),
    }


# -- registry, set-up and scripts (no engine needed) -------------------------------------------
def test_registry_names_and_unknown_engine():
    assert ENGINE_NAMES == ("liggghts", "lammps")
    assert get_engine("LIGGGHTS").name == "liggghts"
    with pytest.raises(DemdtInputError) as err:
        get_engine("edem")
    assert "liggghts" in str(err.value) and "lammps" in str(err.value)


def test_available_reports_install_hints():
    st = available()
    assert set(st) == {"liggghts", "lammps"}
    assert "apt-get install" in st["liggghts"].install_hint and "liggghts" in st["liggghts"].install_hint
    assert "pip install lammps" in st["lammps"].install_hint and "mpich" in st["lammps"].install_hint
    for s in st.values():
        assert ("not installed" in str(s)) != s.installed


def test_setup_geometry_matches_demdt_kernel():
    p = pairs()["spheres"]
    s = make_setup(p, "hertz", 1.0, 1e-7, initial_gap=1e-4)
    assert s.law == "hertz-mindlin" and s.x_a == 0.0
    assert s.x_b == 0.03 + 0.02 + 1e-4
    assert (s.v_a, s.v_b) == p.split_velocity(1.0)
    w = make_setup(pairs()["wall"], "linear", 1.0, 1e-7, initial_gap=1e-4)
    assert w.x_b == 0.03 + 1e-4 and (w.v_a, w.v_b) == (1.0, 0.0)
    pw = pairs()["wall"]  # LIGGGHTS' hooke rule (demdt.laws.linear) at the characteristic velocity = v
    assert w.stiffness == linear.stiffness_liggghts(pw.effective_mass, pw.effective_radius, pw.effective_youngs_modulus,
                                                    1.0)
    assert w.steps * w.dt > 1e-4 / 1.0 + estimate_contact_time(pairs()["wall"], "linear", 1.0, w.stiffness)


@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_traits_use_the_shared_vocabularies_and_drive_the_script(name):
    from demdt.integrators import get_integrator
    from demdt.laws import DAMPING_RULES, get_law
    eng = get_engine(name)
    t = eng.traits
    assert isinstance(t, EngineTraits)
    assert get_integrator(t.integrator).name == t.integrator and t.damping in DAMPING_RULES
    assert t.laws and all(get_law(law).name == law for law in t.laws)
    assert set(t.stiffness_rules) <= set(linear.STIFFNESS_RULES)
    p = pairs()["spheres"]
    with_nt = eng.script(make_setup(p, "hertz", 1.0, 1e-7, no_tension=True))
    without = eng.script(make_setup(p, "hertz", 1.0, 1e-7))
    assert f"fix integrate all {t.integrator_command}" in with_nt
    assert t.no_tension in with_nt and t.no_tension not in without


def test_adapter_must_declare_traits():
    with pytest.raises(TypeError, match="traits"):
        class NoTraits(Engine):  # noqa: F841 (refused at definition)
            name = "none"


def test_engine_refuses_a_law_its_traits_do_not_list(fake_engine):
    class HertzOnly(fake_engine):
        traits = dataclasses.replace(fake_engine.traits, laws=("hertz-mindlin",))
    setup = make_setup(pairs()["spheres"], "linear", 1.0, 1e-6)
    with pytest.raises(DemdtInputError) as err:
        HertzOnly().run_setups([setup])
    assert err.value.parameter == "law"
    assert HertzOnly().run_setups([make_setup(pairs()["spheres"], "hertz", 1.0, 1e-6)])[0].ok


@pytest.mark.parametrize("kw, parameter", [
    (dict(law="euler"), "law"), (dict(velocity=0.0), "velocity"), (dict(dt=-1.0), "dt"),
    (dict(initial_gap=-1e-3), "initial_gap"), (dict(steps=0), "steps"),
    (dict(law="hertz", stiffness=1e6), "stiffness"), (dict(characteristic_velocity=0.0), "characteristic_velocity"),
])
def test_setup_rejects_bad_input(kw, parameter):
    args = dict(law="linear", velocity=1.0, dt=1e-6) | kw
    with pytest.raises(DemdtInputError) as err:
        make_setup(pairs()["spheres"], args.pop("law"), args.pop("velocity"), args.pop("dt"), **args)
    assert err.value.parameter == parameter


def test_liggghts_script_models_and_options():
    eng = get_engine("liggghts")
    p, w = pairs()["spheres"], pairs()["wall"]
    s = eng.script(make_setup(p, "hertz", 1.0, 1e-7, no_tension=True))
    assert "pair_style gran model hertz tangential history limitForce on" in s
    assert "youngsModulus peratomtype 210000000000.0 63000000000.0" in s
    assert "coefficientRestitution peratomtypepair 2 0.8 0.8 0.8 0.8" in s
    assert "hard_particles yes" in s and "fix integrate all nve/sphere" in s
    s = eng.script(make_setup(p, "linear", 1.0, 1e-7, characteristic_velocity=3.0))
    assert "model hooke tangential history limitForce off" in s and "characteristicVelocity scalar 3.0" in s
    s = eng.script(make_setup(w, "linear", 1.0, 1e-7, stiffness=1e7))
    assert "model hooke/stiffness tangential history absolute_damping on limitForce off" in s
    # fix wall/gran wants the settings after its own keywords
    assert re.search(r"fix wall all wall/gran model hooke/stiffness tangential history primitive type 2 "
                     r"xplane 0\.03 absolute_damping on limitForce off", s)
    setup = make_setup(w, "linear", 1.0, 1e-7, stiffness=1e7)
    assert f"gamman_abs peratomtypepair 2 {setup.damping!r}" in s
    assert setup.damping == 2 * setup.damping_ratio * math.sqrt(w.effective_mass * 1e7)


def test_lammps_script_passes_demdt_effective_modulus():
    eng = get_engine("lammps")
    p, w = pairs()["spheres"], pairs()["wall"]
    s = eng.script(make_setup(p, "hertz", 1.0, 1e-7, no_tension=True))
    e2 = repr(2 * p.effective_youngs_modulus)
    assert f"pair_coeff * * hertz/material {e2} 0.8 0.0 tangential linear_history 0.0 0.0 0.0 " \
           "damping coeff_restitution limit_damping" in s
    s = eng.script(make_setup(w, "linear", 1.0, 1e-7, stiffness=1e7))
    assert "fix wall all wall/gran granular hooke 10000000.0 0.7 tangential linear_history 0.0 0.0 0.0 " \
           "damping coeff_restitution xplane NULL 0.03" in s and "limit_damping" not in s


def test_liggghts_rejects_what_liggghts_rejects():
    eng = get_engine("liggghts")
    soft = Material(1000.0, 1e7, -0.2, 0.5)
    with pytest.raises(DemdtInputError):
        eng.check_setup(make_setup(Pair.spheres(soft, 0.01), "hertz", 1.0, 1e-6))
    low_e = Pair.spheres(PAPER_STEEL, 0.03, restitution=0.04)
    with pytest.raises(DemdtInputError):
        eng.check_setup(make_setup(low_e, "hertz", 1.0, 1e-6))


# -- agreement with demdt.collide -----------------------------------------------------------
def _cases():
    """(key, setup kwargs) for every combination the engine is checked on."""
    cases = []
    for geo, p in pairs().items():
        for law in ("hertz-mindlin", "linear"):
            for nt in (False, True):
                for f in FRACTIONS:
                    cases.append(((geo, law, nt, None, f), dict(pair=p, law=law, no_tension=nt)))
        for nt in (False, True):   # linear law with a given stiffness (LIGGGHTS: hooke/stiffness)
            for f in FRACTIONS:
                cases.append(((geo, "linear", nt, 2e7, f), dict(pair=p, law="linear", no_tension=nt, stiffness=2e7)))
    return cases


def _gap(engine, pair, law, dt):
    """0, or off the step grid where the engine's wall counts exact touching as contact (docs/engines.md)."""
    touching = engine.wall_touching(pair, law)
    return 0.0 if touching is None else touching.off_grid_phase * VELOCITY * dt


def _demdt(pair, law, no_tension, stiffness, fractions, engine):
    from demdt.batch import collide
    kw = dict(pair=pair, velocity=VELOCITY, law=law, no_tension=no_tension, integrator="velocity-verlet")
    if stiffness is not None:
        kw["stiffness"] = stiffness
    dts = np.asarray(collide(dt_fraction=list(fractions), **kw).dt, dtype=float)
    gaps = np.array([_gap(engine, pair, law, dt) for dt in dts])
    return dts, gaps, collide(dt=dts, initial_gap=gaps, **kw)


@pytest.fixture(scope="module", params=ENGINE_NAMES)
def agreement(request, require_engine):
    name = request.param
    eng = require_engine(name)
    groups = {}
    for key, kw in _cases():
        groups.setdefault(key[:4], kw)
    setups, keys, ours = [], [], {}
    for gkey, kw in groups.items():
        dts, gaps, res = _demdt(kw["pair"], kw["law"], kw["no_tension"], kw.get("stiffness"), FRACTIONS, eng)
        for f, dt, g, e_d, st, n_c in zip(FRACTIONS, dts, gaps, np.asarray(res.restitution), np.asarray(res.status),
                                          np.asarray(res.contact_steps)):
            key = gkey + (f,)
            ours[key] = (float(e_d), str(st), int(n_c))
            setups.append(make_setup(kw["pair"], kw["law"], VELOCITY, float(dt), stiffness=kw.get("stiffness"),
                                     no_tension=kw["no_tension"], initial_gap=float(g)))
            keys.append(key)
    results = eng.run_setups(setups, timeout=240)
    return name, dict(zip(keys, results)), ours


@pytest.mark.parametrize("geo", ["spheres", "wall"])
@pytest.mark.parametrize("law, stiffness", [("hertz-mindlin", None), ("linear", None), ("linear", 2e7)])
@pytest.mark.parametrize("no_tension", [False, True])
def test_engine_matches_demdt_velocity_verlet(agreement, geo, law, no_tension, stiffness):
    name, theirs, ours = agreement
    for f in FRACTIONS:
        key = (geo, law, no_tension, stiffness, f)
        res: EngineResult = theirs[key]
        e_d, st, n_c = ours[key]
        assert st == "ok"
        assert res.status == "ok", f"{name} {key}: {res.message}\n{res.script}"
        assert abs(res.restitution - e_d) <= AGREEMENT * e_d, (name, key, res.restitution, e_d)
        assert res.contact_steps == n_c, (name, key)   # the steps that ended in contact, counted by the engine
        assert res.final_overlap < 0 and res.wall_time_s > 0


def test_coarse_steps_really_differ_from_fine(agreement):
    """The checked range is not trivially converged: e at t_c/10 differs from t_c/500."""
    _, theirs, _ = agreement
    k = ("spheres", "hertz-mindlin", False, None)
    assert abs(theirs[k + (0.1,)].restitution - theirs[k + (0.002,)].restitution) > 1e-3


# -- documented differences ------------------------------------------------------------------
@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_wall_touching_quirk_is_declared_where_it_is_real(name, require_engine):
    """A sphere touching the wall at t = 0, linear law: LIGGGHTS' fix wall/gran counts overlap == 0 as
    contact and its hooke dashpot acts at t = 0 (demdt: no), as its traits declare; LAMMPS declares no
    such quirk and agrees at touching. Off the step grid both agree."""
    from demdt.batch import collide
    eng = require_engine(name)
    w = pairs()["wall"]
    dt = 2e-6
    quirk = eng.wall_touching(w, "linear")
    assert (quirk is not None) == (name == "liggghts")
    assert eng.wall_touching(w, "hertz-mindlin") is None and eng.wall_touching(pairs()["spheres"], "linear") is None
    phase = 0.3 if quirk is None else quirk.off_grid_phase
    touching, off_grid = eng.run_setups([make_setup(w, "linear", VELOCITY, dt),
                                         make_setup(w, "linear", VELOCITY, dt, initial_gap=phase * VELOCITY * dt)])
    ours = collide(pair=w, velocity=VELOCITY, law="linear", dt=dt, initial_gap=[0.0, phase * VELOCITY * dt])
    e0, e1 = np.asarray(ours.restitution)
    if quirk is None:
        assert abs(touching.restitution - e0) <= AGREEMENT * e0
    else:
        assert abs(touching.restitution - e0) > 1e-4            # the documented difference
    assert abs(off_grid.restitution - e1) <= AGREEMENT * e1


def test_liggghts_check_timestep_gran_formulas(liggghts_available, tmp_path):
    """Our record of fix check/timestep/gran reproduces the fractions the engine prints."""
    eng = liggghts_available
    from demdt.engines.liggghts import check_timestep_hertz_time, check_timestep_rayleigh_time
    p = Pair.spheres(PAPER_STEEL, 0.03)
    s = make_setup(p, "hertz", VELOCITY, 1e-7, initial_gap=0.01, steps=1)
    script = eng.script(s).replace("fix integrate all nve/sphere",
                                   "fix integrate all nve/sphere\nfix ctg all check/timestep/gran 1 0.5 0.5")
    script = script.replace("thermo_style custom step atoms",
                            "thermo_style custom step f_ctg[1] f_ctg[2]\nthermo_modify format float %.17g")
    script = script.replace(f"thermo {s.steps}", "thermo 1")
    out = eng.run_input(script, str(tmp_path), timeout=60, input_name="in.ctg").stdout
    m = re.search(r"^\s+1\s+(\S+)\s+(\S+)\s*$", out, re.M)
    assert m, out
    f_rayleigh, f_hertz = float(m.group(1)), float(m.group(2))
    assert f_rayleigh == pytest.approx(1e-7 / check_timestep_rayleigh_time(PAPER_STEEL, 0.03), rel=1e-14)
    assert f_rayleigh == pytest.approx(1e-7 / PAPER_STEEL.rayleigh_time(0.03), rel=1e-14)
    # no contact yet: every speed is still the initial VELOCITY/2
    assert f_hertz == pytest.approx(1e-7 / check_timestep_hertz_time(PAPER_STEEL, 0.03, VELOCITY / 2), rel=1e-14)


def test_lammps_wall_modulus_is_from_wall_coefficients_only(lammps_available):
    """fix wall/gran hertz/material: E* = E/(2(1 - nu^2)) of the fix's own E, nu (not a rigid wall)."""
    eng = lammps_available
    from demdt.batch import collide
    w = Pair.sphere_wall(PAPER_STEEL, 0.03)      # steel on steel: E* = E/(2(1 - nu^2))
    s = make_setup(w, "hertz", VELOCITY, 2e-6)
    script = eng.script(s)
    native = script.replace(f"hertz/material {2 * w.effective_youngs_modulus!r} 0.75 0.0",
                            "hertz/material 210000000000.0 0.75 0.3")
    assert native != script
    eng2 = get_engine("lammps")
    eng2.script = lambda setup: native  # the same run with the steel's own E, nu
    r_native = eng2.run_setups([s])[0]
    ours = collide(pair=w, velocity=VELOCITY, law="hertz-mindlin", dt=2e-6)
    assert r_native.restitution == pytest.approx(float(np.asarray(ours.restitution)), rel=1e-12)


# -- validate() and the CLI (a fake engine: no real engine needed) -----------------------------
def test_validate_table_rows_and_verdict(fake_engine):
    p = pairs()["spheres"]
    rep = validation.validate(fake_engine(), p, "hertz-mindlin", VELOCITY, [0.1, 0.01], tolerance=1e-9)
    assert rep.ok and len(rep.rows) == 2 and rep.max_rel_diff <= 1e-9
    r = rep.rows[0]
    assert isinstance(r, ValidationRow) and r.fraction == 0.1
    assert r.alpha_demdt == pytest.approx(100 * abs(r.e_demdt - 0.8) / 0.8)
    assert "agree" in rep.format_table()
    json.dumps(rep.to_dict())
    bad = validation.validate(fake_engine(1 + 1e-6), p, "hertz-mindlin", VELOCITY, [0.1], tolerance=1e-9)
    assert not bad.ok and "DISAGREE" in bad.format_table()


def _cli(monkeypatch, capsys, argv, engine):
    import argparse
    monkeypatch.setattr(V, "get_engine", lambda name: engine)
    parser = V.configure_parser(argparse.ArgumentParser(prog="demdt validate"))
    args = parser.parse_args(argv)
    code = args.func(args)
    return code, capsys.readouterr()


def test_cli_exit_codes(monkeypatch, capsys, fake_engine):
    base = ["--engine", "lammps", "--fractions", "0.1,0.02"]
    code, out = _cli(monkeypatch, capsys, base + ["--json"], fake_engine())
    assert code == 0 and json.loads(out.out)["ok"] is True
    code, out = _cli(monkeypatch, capsys, base + ["--law", "linear", "--wall", "--no-tension"], fake_engine(1.001))
    assert code == 1 and "DISAGREE" in out.out
    code, out = _cli(monkeypatch, capsys, base + ["--radius", "3kg"], fake_engine())
    assert code == 2 and "radius" in out.err
    code, out = _cli(monkeypatch, capsys, base + ["--material", "unobtainium"], fake_engine())
    assert code == 2


def test_cli_not_installed(monkeypatch, capsys, fake_engine):
    class Missing(fake_engine):
        name = "lammps"
        install_hint = "pip install lammps mpich"

        def is_installed(self):
            return False
    code, out = _cli(monkeypatch, capsys, ["--engine", "lammps"], Missing())
    assert code == 2 and "pip install lammps mpich" in out.err


@pytest.mark.parametrize("name", ENGINE_NAMES)
def test_validate_against_real_engines(name, require_engine, paper_steel_pair):
    """End to end: both engines agree with demdt at 1e-9 on the paper's steel balls."""
    eng = require_engine(name)
    rep = validation.validate(eng, paper_steel_pair, "linear", VELOCITY, [0.05, 0.005], tolerance=1e-9)
    assert rep.ok, rep.format_table()
    assert rep.engine_version and rep.case["integrator"] == eng.traits.integrator


def test_lammps_in_process_equals_worker(lammps_available):
    s = make_setup(pairs()["spheres"], "hertz", VELOCITY, 1e-6, no_tension=True)
    a = get_engine("lammps").run_setups([s])[0]
    b = get_engine("lammps", in_process=True).run_setups([s])[0]
    assert a.ok and b.ok and a.restitution == b.restitution


# -- the shared case flags (demdt.cli.args) --------------------------------------------------------
SHARED_FLAGS = {"--material", "--density", "--youngs-modulus", "--poisson-ratio", "--restitution", "--radius",
                "--diameter", "--radius-b", "--wall", "--wall-material", "--model", "--law", "--stiffness",
                "--stiffness-rule", "--characteristic-velocity", "--no-tension"}


def test_validate_uses_the_shared_case_flags():
    from demdt.cli import build_parser
    top = build_parser()
    sub = next(a for a in top._actions if a.choices and "validate" in a.choices).choices
    def flags(p):
        return {s for a in p._actions for s in a.option_strings}
    assert SHARED_FLAGS <= flags(sub["validate"])
    assert SHARED_FLAGS <= flags(sub["collide"])   # the same names as the other subcommands


def test_cli_shared_flags_build_the_pair(monkeypatch, capsys, fake_engine):
    code, out = _cli(monkeypatch, capsys, ["--engine", "lammps", "--fractions", "0.1", "--json",
                                           "--material-b", "glass", "--radius-b", "2cm", "--restitution", "0.8",
                                           "--density", "7.8g/cm^3"],
                     fake_engine())
    case = json.loads(out.out)["case"]
    assert code == 0 and case["restitution"] == 0.8 and case["radius_b"] == 0.02 and "glass" in case["pair"]
    code, out = _cli(monkeypatch, capsys, ["--engine", "lammps", "--fractions", "0.1", "--json", "--diameter", "4cm",
                                           "--model", "hooke", "--stiffness-rule", "rayleigh", "--wall"], fake_engine())
    d = json.loads(out.out)
    assert code == 0 and d["law"] == "linear" and d["case"]["radius_a"] == 0.02 and d["case"]["is_wall"]
    from demdt.laws import get_law
    k = get_law("linear").constants(Pair.sphere_wall(PAPER_STEEL, 0.02), stiffness_rule="rayleigh").stiffness
    assert d["case"]["stiffness"] == k


@pytest.mark.parametrize("argv, flag", [
    (["--integrator", "symplectic-euler"], "--integrator"), (["--damping", "calibrated"], "--damping"),
    (["--radius", "3cm", "--radius", "2cm"], "--radius"), (["--wall", "--radius-b", "2cm"], "--wall"),
    (["--wall-material", "glass"], "--wall-material"), (["--poisson-ratio", "0.7"], "--poisson-ratio"),
    (["--tolerance", "abc"], "--tolerance"), (["--model", "euler"], "--model"),
])
def test_cli_bad_case_flags_exit_2(monkeypatch, capsys, argv, flag, fake_engine):
    code, out = _cli(monkeypatch, capsys, ["--engine", "lammps"] + argv, fake_engine())
    assert code == 2 and flag in out.err
