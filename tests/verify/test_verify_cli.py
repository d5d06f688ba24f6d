"""``demdt verify`` on the command line: the drum's ``--quick`` run for real in LIGGGHTS, and every bad input.

The real run (one, shared by the tests of this module): ``demdt verify drum --quick --html DIR`` runs the
drum at demdt's step, twice it and half of it (the reference) for 0.6 s each. What is asserted:

* the ladder is ``demdt recommend``'s: its first rung is recommend's step for the drum's contacts and speed
  range, exactly, and the rules' rungs are the rules rows of that call;
* every run ends ``ok`` with all 60 balls (same initial state);
* demdt's step holds: every observable agrees with the reference within 3 combined standard errors (exit 0);
* twice demdt's step is clearly too large for the rotational kinetic energy: it is more than 10 % above the
  reference. (Measured over four seeds: +17 % to +41 %, 1.7 to 3.9 sigma; demdt's step: -5 % to -16 %,
  within 2.1 sigma. Not "beyond 3 sigma": in 0.6 s the window holds about two lifter periods.)
* the impact spectrum (the last 0.1 s, docs/verify.md): every run finds more than 500 impacts at the same
  sample interval, its five observables are among those within 3 sigma at demdt's step, and the
  histogram is in the JSON and the HTML.

Bad inputs give one line on stderr, exit 2, no traceback and nothing written where ``--html`` points.
"""

import json

import pytest
from verify_helpers import BASE_SCRIPT as _BASE
from verify_helpers import run_cli as _run

from demdt.advisor import recommend
from demdt.verify import ladder as ladder_module
from demdt.verify.drum import DrumCase


@pytest.fixture(scope="module")
def quick(liggghts_available, tmp_path_factory):
    html = tmp_path_factory.mktemp("verify") / "report"
    code, out, err = _run(["verify", "drum", "--quick", "--html", str(html)])
    return code, out, err, html


@pytest.mark.slow
def test_quick_drum_holds_and_twice_the_step_does_not(quick):
    code, out, err, html = quick
    assert code == 0, out + err
    data = json.loads((html / "verify.json").read_text())
    rungs = {g["role"]: g for g in data["rungs"]}
    assert [g["status"] for g in data["rungs"]] == ["ok", "ok", "ok", "not-run", "not-run"]
    assert all(rungs[r]["n_particles"] == 60 for r in ("demdt", "2x", "0.5x"))
    assert data["reference"] == "0.5x" and data["status"] == "holds"
    for name in ("torque", "ke_trans", "ke_rot", "impact_rate", "impact_energy", "impact_e90", "impact_e99",
                 "impact_fraction"):
        assert abs(rungs["demdt"]["observables"][name]["z"]) < 3.0, name
    spectra = [rungs[r]["spectra"]["impacts"] for r in ("demdt", "2x", "0.5x")]
    assert all(h["impacts"] > 500 for h in spectra)
    assert len({round(h["sample_interval_s"], 12) for h in spectra}) == 1      # 7.986 us at all three
    assert rungs["2x"]["observables"]["ke_rot"]["relative_difference"] > 0.10
    # the torque opposes the drum's rotation at every step
    assert all(rungs[r]["observables"]["torque"]["mean"] < 0 for r in ("demdt", "2x", "0.5x"))


@pytest.mark.slow
def test_quick_ladder_is_demdt_recommend(quick):
    _, _, _, html = quick
    data = json.loads((html / "verify.json").read_text())
    case = DrumCase()
    rec = recommend(case.contacts(), velocity=case.speed_range())
    rungs = {g["role"]: g for g in data["rungs"]}
    assert rungs["demdt"]["dt_s"] == rec.dt_s
    assert rungs["2x"]["dt_s"] == 2 * rec.dt_s and rungs["0.5x"]["dt_s"] == 0.5 * rec.dt_s
    rules = {r.name: r.dt_s for r in rec.rules}
    assert rungs["rayleigh"]["dt_s"] == rules[ladder_module.RAYLEIGH_RULE]
    assert rungs["t_c/50"]["dt_s"] == rules[ladder_module.TC50_RULE]
    assert data["recommendation"]["velocity_range_m_s"] == list(case.speed_range())


@pytest.mark.slow
def test_quick_outputs(quick):
    code, out, err, html = quick
    lines = out.splitlines()
    assert lines[0].startswith("demdt verify drum: ")
    assert lines[-1].startswith("verdict: holds: ")
    for name in ("torque:", "ke_trans:", "ke_rot:"):
        assert any(ln.strip().startswith(name) for ln in lines), name
    assert any(ln.split()[:1] == ["rayleigh"] and "not-run" in ln for ln in lines)
    assert sorted(p.name for p in html.iterdir()) == [
        "impact_e90.png", "impact_e99.png", "impact_energy.png", "impact_fraction.png", "impact_rate.png",
        "index.html", "ke_rot.png", "ke_trans.png", "spectrum_impacts.png", "torque.png", "verify.json"]
    assert "Verdict: holds" in (html / "index.html").read_text()
    assert "Spectrum: impacts" in (html / "index.html").read_text()
    assert [p.name for p in html.parent.iterdir()] == ["report"]     # no temporary directory left


# ----------------------------------------------------------------------------- bad inputs
def _script(tmp_path, body):
    path = tmp_path / "in.user"
    path.write_text(body)
    return path




@pytest.mark.parametrize("argv, message", [
    (["nosuch"], "valid cases are "),
    ([], "give a built-in case"),
    (["drum", "--observable", "nope"], "drum has the observables torque, ke_trans, ke_rot, impact_rate"),
    (["drum", "--jobs", "0"], "--jobs"),
    (["drum", "--np", "1.5"], "--np"),
    (["drum", "--time", "-1"], "--time"),
    (["drum", "--velocity", "1..2"], "applies to a script only"),
    (["missing/in.liggghts"], "no such file"),
])
def test_bad_arguments(argv, message, tmp_path):
    code, out, err = _run(["verify"] + argv + ["--html", str(tmp_path / "rep")])
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_html_parent_must_exist(tmp_path):
    code, _, err = _run(["verify", "drum", "--html", str(tmp_path / "no" / "rep")])
    assert code == 2 and "parent directory does not exist" in err


@pytest.mark.parametrize("body, message", [
    (_BASE, "has no 'run' command"),
    (_BASE + "run 1000\n" + "fix wall all mesh/surface file drum.stl type 2\n"
     "fix w all wall/gran model hertz tangential history mesh n_meshes 1 meshes wall\nrun 1000\n",
     "mesh file 'drum.stl' not found"),
    (_BASE + "run 1000\n", None),       # with --observable nope
    (_BASE + "variable n equal 1000\nrun ${n}\n", "literal step count"),
    (_BASE.replace("timestep 1e-6\n", "timestep 1e-6\ntimestep 2e-6\n") + "run 10\n", "exactly one 'timestep'"),
    (_BASE.replace("thermo_style custom step atoms c_rke\n", "") + "run 10\n", "thermo_style custom step"),
    (_BASE + "variable n equal 10\nfix avg all ave/time ${n} 1 10 c_rke\nrun 10\n", "literal Nevery Nrepeat Nfreq"),
], ids=["no-run", "missing-mesh", "unknown-observable", "run-variable", "two-timesteps", "no-thermo-style",
        "ave-time-variable"])
def test_bad_scripts(tmp_path, body, message):
    path = _script(tmp_path, body)
    extra = ["--observable", "nope"] if message is None else []
    code, out, err = _run(["verify", str(path), "--html", str(tmp_path / "rep")] + extra)
    assert code == 2 and out == "", err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert (message or "observable 'nope' is not a thermo_style custom keyword of the script; it has c_rke") in err
    assert "in.user:" in err                                  # names the file (and the line where there is one)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.user"]


@pytest.mark.slow
def test_a_ladder_that_would_take_days_is_refused(tmp_path):
    code, out, err = _run(["verify", "drum", "--time", "3h", "--html", str(tmp_path / "rep")])
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert "particle-steps" in err and f"x {DrumCase().n_balls} particles" in err and "--time" in err
    assert list(tmp_path.iterdir()) == []


def test_list():
    code, out, _ = _run(["verify", "--list"])
    assert code == 0
    assert any(line.startswith("drum: ") for line in out.splitlines()) and "    ke_rot " in out


def test_np_runs_under_mpirun(liggghts_available, tmp_path):
    import shutil

    if not shutil.which("mpirun.openmpi"):   # liggghts depends on mpi-default-bin (Open MPI) on Debian
        pytest.skip("no Open MPI mpirun")
    text = "units si\natom_style granular\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
    proc = liggghts_available.run_input(text, str(tmp_path), timeout=120.0, np=2)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 by 1 by 2 MPI processor grid" in proc.stdout


def test_np_must_be_a_whole_number(tmp_path):
    from demdt.engines import get_engine
    from demdt.errors import DemdtInputError

    eng = get_engine("liggghts")
    if not eng.is_installed():
        pytest.skip("liggghts is not installed")
    with pytest.raises(DemdtInputError, match="MPI processes"):
        eng.run_input("", str(tmp_path), timeout=10.0, np=0)


def test_liggghts_missing_is_one_line(monkeypatch, tmp_path):
    monkeypatch.setenv("DEMDT_LIGGGHTS", str(tmp_path / "no-liggghts"))
    code, out, err = _run(["verify", "drum", "--quick", "--html", str(tmp_path / "rep")])
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert "liggghts is not installed; install with: apt-get" in err
    assert list(tmp_path.iterdir()) == []


def test_packing_cap_is_parsed_and_passed_to_the_bed():
    import argparse

    from demdt.verify.bed import BedCase
    from demdt.verify.cli import _load_case, configure_parser

    parser = argparse.ArgumentParser()
    configure_parser(parser)
    case = _load_case("bed", parser.parse_args(["bed", "--packing-cap"]))
    assert isinstance(case, BedCase) and case.packing_cap is True
    assert case.law_options() == BedCase(packing_cap=True).law_options() != {}
    assert _load_case("bed", parser.parse_args(["bed"])).packing_cap is False


@pytest.mark.parametrize("target", ["drum", "script"])
def test_packing_cap_elsewhere_is_one_line(target, tmp_path):
    if target == "script":
        target = str(_script(tmp_path, _BASE + "run 1000\n"))
    code, out, err = _run(["verify", target, "--packing-cap", "--html", str(tmp_path / "rep")])
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "Traceback" not in err
    assert "--packing-cap" in err and "packing cap: bed" in err
    assert not (tmp_path / "rep").exists()
