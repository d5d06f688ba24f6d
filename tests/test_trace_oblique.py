"""The oblique trace (``demdt collide --trace`` with an impact angle, friction and spins) ends in the
batch kernel's state for the same case: final velocities and spins equal to round-off."""

import csv
import json

import numpy as np
import pytest

from demdt import Material, Pair
from demdt.batch import collide, trace

STEEL = Material(7800.0, 2.1e11, 0.3, 0.75, friction=0.3)
GLASS = Material(2500.0, 6.3e10, 0.22, 0.9, friction=0.3)
PAIRS = {"spheres": Pair.spheres(STEEL, 0.03, GLASS, 0.01), "wall": Pair.sphere_wall(STEEL, 0.01, GLASS)}


@pytest.mark.parametrize("which", ["spheres", "wall"])
@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
@pytest.mark.parametrize("geometry", ["fixed-normal", "turning-normal"])
@pytest.mark.parametrize("u, spin_a", [(0.4, 0.0), (6.0, 0.0), (1.0, 120.0)])   # stick, gross slip, spin
def test_oblique_trace_ends_in_the_batch_kernels_state(which, engine, geometry, u, spin_a):
    pair = PAIRS[which]
    kw = dict(pair=pair, velocity=2.0, tangential_velocity=u, spin_a=spin_a, spin_b=0.0 if pair.is_wall else -40.0,
              dt_fraction=0.01, phase=0.37, tangential_engine=engine, geometry=geometry)
    r = collide(**kw)[()]
    tr = trace(**kw)
    assert r.ok and len(tr["time"]) == r.steps + 1
    assert (tr["velocity_a"][-1] - tr["velocity_b"][-1]) == pytest.approx(r.normal_velocity_after, rel=1e-13)
    assert (tr["tangential_velocity_a"][-1] - tr["tangential_velocity_b"][-1]) == pytest.approx(
        r.tangential_velocity_after, rel=1e-12, abs=1e-14)
    assert tr["spin_a"][-1] == pytest.approx(r.spin_a_after, rel=1e-12, abs=1e-12)
    assert tr["spin_b"][-1] == pytest.approx(r.spin_b_after, rel=1e-12, abs=1e-12)
    assert r.spin_a_after != spin_a   # friction acted: the comparison is not of untouched initial values
    assert np.max(tr["overlap"]) == pytest.approx(r.max_overlap, rel=1e-13)


def test_collide_cli_trace_of_an_oblique_case(tmp_path, capsys):
    from demdt.cli import main

    path = tmp_path / "trace.csv"
    assert main(["collide", "--velocity", "3", "--impact-angle", "40deg", "--friction", "0.3", "--spin-a", "50",
                 "--dt-fraction", "0.01", "--phase", "0.2", "--trace", str(path), "--json"]) == 0
    case = json.loads(capsys.readouterr().out)      # one case: one JSON object
    rows = list(csv.DictReader(path.open()))
    last = rows[-1]
    v_n = float(last["velocity_a_m_s"]) - float(last["velocity_b_m_s"])
    # the CLI's trace is the first case's: V_n = 3 cos 40 deg; it ends at the batch kernel's rebound
    e = -v_n / (3.0 * np.cos(np.radians(40.0)))
    assert e == pytest.approx(case["restitution"], rel=1e-12)
    kw = dict(velocity=3.0, impact_angle=40.0, friction=0.3, spin_a=50.0, dt_fraction=0.01, phase=0.2)
    r = collide(**kw)[()]
    tr = trace(**kw)
    assert len(rows) == len(tr["time"]) and float(last["time_s"]) == tr["time"][-1]
    assert tr["spin_a"][-1] == pytest.approx(r.spin_a_after, rel=1e-12)
    assert case["spin_a_rad_s"] == pytest.approx(r.spin_a_after, rel=1e-12)
