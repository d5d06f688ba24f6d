"""The drum case without an engine: its script, initial state, input checks and run statuses."""

import math
import subprocess

import numpy as np
import pytest

from demdt.errors import DemdtInputError
from demdt.model.presets import get_preset
from demdt.verify import impacts
from demdt.verify.drum import (BLOW_UP_FACTOR, GRAVITY, LOG_FILE, DrumCase, parse_thermo, run_drum)


def test_critical_speed_and_rotation_period():
    case = DrumCase(drum_radius=0.1, ball_radius=0.005, speed_fraction=0.5, n_balls=10)
    assert case.critical_speed == pytest.approx(math.sqrt(GRAVITY / 0.095), rel=1e-15)
    period = 2 * math.pi / (0.5 * case.critical_speed)
    line = next(ln for ln in case.script(1e-6, 0.01, 1e-3).splitlines() if "move/mesh" in ln)
    assert float(line.split()[-1]) == pytest.approx(period, rel=1e-11)


def test_script_has_the_documented_setup():
    case = DrumCase(n_balls=30)
    text = case.script(2e-6, 0.1, 1e-3)
    lines = text.splitlines()
    for needed in ("units si", "atom_style granular", "boundary f f f", "hard_particles yes",
                   "pair_style gran model hertz tangential history", "timestep 2e-06",
                   "fix integr all nve/sphere", "compute rke all erotate/sphere", "compute kt all ke",
                   "thermo 500", "thermo_modify lost ignore norm no", "fix avg all ave/time 1 500 500 "
                   "c_kt c_rke f_cad[5] c_xcm[1] c_xcm[3]"):
        assert needed in lines, needed
    assert "fix cad all mesh/surface/stress file drum.stl type 2 reference_point 0 0 0" in lines
    # one run of 50 000 steps; the contacts dumped every 4 steps (the impact sample interval 8.2 us over
    # 2 us) over its last sixth (from a multiple of the thermo interval): no second run
    assert [ln for ln in lines if ln.startswith("run ")] == ["run 50000"]
    k = lines.index("variable impact_next equal 41500+(step>=41500)*(step+4-41500)")
    assert lines[k - 2:k] == ["compute imp all pair/gran/local pos vel id delta",
                              "compute imw all wall/gran/local pos vel id delta"]
    assert lines[k + 1].startswith("dump impd_p all local 4 pairs.dump c_imp[1] ")
    assert lines[k + 2] == "dump_modify impd_p every v_impact_next flush no"
    assert lines[k + 3].startswith("dump impd_w all local 4 walls.dump c_imw[1] ")
    assert sum(ln.startswith("create_atoms 1 single") for ln in lines) == 30
    m = get_preset("steel")
    assert f"fix m1 all property/global youngsModulus peratomtype {m.youngs_modulus:.12g} {m.youngs_modulus:.12g}" in lines
    assert f"set group all density {m.density:.12g}" in lines
    # a soft material does not need hard_particles
    soft = DrumCase(n_balls=5, material=get_preset("steel").__class__(1000.0, 5e6, 0.3, 0.5))
    assert "hard_particles yes" not in soft.script(1e-5, 0.1, 1e-3).splitlines()


def test_initial_positions_deterministic_inside_and_apart():
    case = DrumCase(n_balls=80)
    p = case.initial_positions()
    assert np.array_equal(p, DrumCase(n_balls=80).initial_positions())
    assert not np.array_equal(p, DrumCase(n_balls=80, seed=1).initial_positions())
    r = case.ball_radius
    d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p))
    assert d.min() >= 2.2 * r - 2 * math.sqrt(3) * 0.02 * r - 1e-12
    tip = case.drum_radius * math.cos(math.pi / case.segments) - case.lifter_height
    assert np.all(np.hypot(p[:, 0], p[:, 2]) + r < tip)
    assert p[:, 1].min() - r > 0 and p[:, 1].max() + r < case.drum_length
    assert p[:, 2].mean() < 0   # filled from the bottom


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(n_balls=0), "n_balls"),
    (dict(n_balls=100000), "n_balls"),
    (dict(speed_fraction=0.0), "speed_fraction"),
    (dict(ball_radius=0.02), "ball_radius"),
    (dict(segments=8, ball_radius=0.001), "segments"),
    (dict(lifter_height=0.05), "lifter_height"),
    (dict(seed=-1), "seed"),
    (dict(restitution=1.5), "restitution"),
    (dict(material="steel"), "material"),
])
def test_bad_case_names_the_parameter(kwargs, parameter):
    with pytest.raises(DemdtInputError) as err:
        DrumCase(**kwargs)
    assert err.value.parameter == parameter


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(time_step=0.0, simulated_time=1.0, sample_interval=0.1), "time_step"),
    (dict(time_step=1e-6, simulated_time=1.0, sample_interval=1e-7), "sample_interval"),
    (dict(time_step=1e-9, simulated_time=1.0, sample_interval=0.1), "time_step"),
])
def test_bad_run_parameters(kwargs, parameter):
    with pytest.raises(DemdtInputError) as err:
        DrumCase(n_balls=5).script(**kwargs)
    assert err.value.parameter == parameter


class LogEngine:
    """Stands in for LIGGGHTS: writes a drum log with the given rows and (``dumps``) two empty contact dumps."""

    def __init__(self, rows, returncode=0, stdout="", dumps=True):
        self.rows, self.returncode, self.stdout, self.dumps = rows, returncode, stdout, dumps

    def run_input(self, text, directory, *, timeout, np=1):
        with open(f"{directory}/{LOG_FILE}", "w") as fh:
            fh.write("Step Atoms avg[1] avg[2] avg[3] avg[4] avg[5]\n")
            for row in self.rows:
                fh.write(" ".join(str(v) for v in row) + "\n")
            fh.write("Loop time of 1.0 on 1 procs\n")
        for name in (impacts.PAIR_DUMP, impacts.WALL_DUMP) if self.dumps else ():
            with open(f"{directory}/{name}", "w") as fh:
                for step in (900, 1000):
                    fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n"
                             "0 1\n0 1\n0 1\nITEM: ENTRIES " + " ".join(f"c_imp[{k}]" for k in range(1, 17)) + "\n")
        return subprocess.CompletedProcess([], self.returncode, self.stdout, "")


def _rows(n_balls, atoms_last=None, ke_last=1e-3, torque_last=-0.01):
    rows = [[s, n_balls, 1e-3, 1e-4, -0.01, -0.01, -0.03] for s in range(0, 1001, 100)]
    rows[-1][1] = n_balls if atoms_last is None else atoms_last
    rows[-1][2], rows[-1][4] = ke_last, torque_last
    return rows


@pytest.mark.parametrize("rows, status", [
    (_rows(5), "ok"),
    (_rows(5, atoms_last=4), "lost-atoms"),
    (_rows(5, torque_last="nan"), "unstable"),
    (_rows(5, ke_last=1e9), "unstable"),
    (_rows(5)[:5], "failed"),
])
def test_status_from_the_log(rows, status):
    case = DrumCase(n_balls=5)
    r = run_drum(case, 1e-5, 0.01, sample_interval=1e-3, engine=LogEngine(rows))
    assert r.status == status, r.message
    assert (r.message == "") == (status == "ok")
    if status != "failed":
        assert len(r.time) == 11 and r.time[-1] == pytest.approx(0.01)


def test_an_ok_run_without_contact_dumps_failed():
    r = run_drum(DrumCase(n_balls=5), 1e-5, 0.01, sample_interval=1e-3, engine=LogEngine(_rows(5), dumps=False))
    assert r.status == "failed" and r.message.startswith("the contact dumps: ")


def test_an_ok_run_has_its_spectrum():
    r = run_drum(DrumCase(n_balls=5), 1e-5, 0.01, sample_interval=1e-3, engine=LogEngine(_rows(5)))
    assert r.status == "ok" and r.scalars["impact_rate"] == 0.0 and math.isnan(r.scalars["impact_energy"])
    assert r.spectra["impacts"]["impacts"] == 0 and r.spectra["impacts"]["window_s"] == pytest.approx([9e-3, 1e-2])


def test_energy_limit_is_the_documented_scale():
    case = DrumCase(n_balls=5)
    w_r = case.angular_velocity * case.drum_radius
    assert case.energy_scale == pytest.approx(case.charge_mass * (2 * w_r ** 2 + 4 * GRAVITY * case.drum_radius))
    just_below = BLOW_UP_FACTOR * case.energy_scale * 0.99 - 1e-4
    r = run_drum(case, 1e-5, 0.01, sample_interval=1e-3, engine=LogEngine(_rows(5, ke_last=just_below)))
    assert r.status == "ok"


def test_engine_error_is_reported():
    r = run_drum(DrumCase(n_balls=5), 1e-5, 0.01, sample_interval=1e-3,
                 engine=LogEngine([], returncode=1, stdout="ERROR: Lost atoms: original 5 current 4\n"))
    assert r.status == "failed" and r.message.startswith("ERROR: Lost atoms")


def test_parse_thermo_ignores_other_lines():
    text = "junk\nStep Atoms a b c d e\n0 5 1 2 3 4 5\n100 5 1 2 -nan inf 5\nWARNING: x\nLoop time of 1\n"
    d = parse_thermo(text)
    assert d.shape == (2, 7) and math.isnan(d[1, 4]) and math.isinf(d[1, 5])
