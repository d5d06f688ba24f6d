"""The drum case for real in LIGGGHTS: the default drum (60 steel balls, 4 lifters) for 0.6 s at 4 us.

What is asserted, beyond "it ran" (the comparison between steps is ``demdt verify drum --quick``'s test,
tests/verify/test_verify_cli.py):
* the run ends "ok" with all 60 balls at every sample;
* scripts for two steps differ only in the timestep, averaging, thermo, run and contact-dump lines (same
  initial state; the dump's step counts);
* the balls' torque on the drum about +y opposes the drum's positive rotation (mean + 3 stderr < 0), and the
  charge is lifted on the -x side (<x_cm> < 0);
* the steady-state angular-momentum balance of the charge: the mean torque equals M g <x_cm> (the
  torque of gravity on the charge about the axis), within 3 standard errors + 15 % of |T|
  (the charge's angular momentum is only statistically steady over a 0.36 s window).
* the impact spectrum of the last 0.1 s: more than 500 impacts, ball-ball and ball-wall both, and none
  above 1/2 m v_max^2 (v_max the case's top impact speed, :meth:`DrumCase.speed_range`) by more than a bin.
The window is short for the lifters' period (0.16 s), so the blocking error may not reach its plateau
(reported in ``plateau``); the margin covers that.
"""

import numpy as np
import pytest

from demdt.verify.drum import GRAVITY, DrumCase, run_drum
from demdt.verify.stats import block_average

STEP = 4e-6
SIMULATED = 0.6
STARTUP = 0.4


@pytest.fixture(scope="module")
def run(liggghts_available):
    case = DrumCase()
    return case, run_drum(case, STEP, SIMULATED, timeout=300.0, engine=liggghts_available)


@pytest.mark.slow
def test_runs_stable_with_every_ball(run):
    case, r = run
    assert r.status == "ok", r.message
    assert len(r.time) == 401
    assert np.all(r.series["atoms"] == case.n_balls) and r.n_particles == case.n_balls
    assert np.all(np.isfinite(r.series["torque"])) and np.any(r.series["torque"] != 0.0)
    a, b = (case.script(dt, SIMULATED, SIMULATED / 400).splitlines() for dt in (2.5e-6, 5e-6))
    differ = [(x, y) for x, y in zip(a, b) if x != y]
    assert [x.split()[0] for x, _ in differ] == ["timestep", "fix", "thermo", "variable", "dump", "dump", "run"]


@pytest.mark.slow
def test_torque_opposes_rotation_and_balances_gravity(run):
    case, r = run
    weight = case.charge_mass * GRAVITY
    torque, x_cm = r.series["torque"], r.series["x_cm"]
    t = block_average(torque, r.time, startup_fraction=STARTUP)
    assert t.mean + 3 * t.stderr < 0.0
    # the charge is lifted on the -x side (the wall at -x moves up)
    assert block_average(x_cm, r.time, startup_fraction=STARTUP).mean < 0.0
    gap = block_average(torque - weight * x_cm, r.time, startup_fraction=STARTUP)
    assert abs(gap.mean) <= 3 * gap.stderr + 0.15 * abs(t.mean)


@pytest.mark.slow
def test_impact_spectrum_is_bounded_by_the_top_speed(run):
    case, r = run
    h = r.spectra["impacts"]
    assert h["impacts"] > 500 and sum(h["counts_ball_ball"]) > 100 and sum(h["counts_ball_wall"]) > 100
    counts = np.add(h["counts_ball_ball"], h["counts_ball_wall"])
    top = h["edges_J"][int(np.flatnonzero(counts)[-1]) + 1]
    bound = 0.5 * case.material.sphere_mass(case.ball_radius) * case.speed_range()[1] ** 2
    assert top <= bound * 10 ** 0.25 and h["above"] == 0
    assert r.scalars["impact_rate"] > 0 and 0 < r.scalars["impact_e90"] < r.scalars["impact_e99"] < bound
