"""The impact estimator for real in LIGGGHTS 3.8: head-on collisions at a known speed.

Six pairs of the drum's steel balls (r = 4 mm, e = 0.8) approach head-on at 2 m/s (the drum's top impact
speed is 2.24 m/s), and six balls fall at 1.2 m/s onto a floor (a mesh) that rises at 0.8 m/s (2 m/s
relative: the wall's own velocity must be subtracted). No gravity. The gaps are set so that the onsets
fall at six phases of the sample interval, and the contacts are dumped with the drum's interval (the
contact time / 2.5: 8 us) by the drum's own commands (:func:`demdt.verify.impacts.sampling_lines`). At demdt's
step for the drum (3.993 us, two steps a sample) and at twice it (7.986 us, every step):

* the dump's columns are where the module says (ids, the mesh's velocity at the contact point);
* every collision is found once, as ball-ball or ball-wall;
* each energy is 1/2 m* v^2 (m* = m/2 for the pairs, m for the ball on the floor) within 1e-4 at both
  steps (measured: 8e-6 and 1.4e-6; the dump's 6 significant digits are the limit): the backward run is
  the engine's own step inverted. The first sample's 1/2 m* w^2 alone is more than 10 % low for some.
"""


import numpy as np
import pytest

from demdt.verify import impacts as im
from demdt.verify.drum import DrumCase
from demdt.verify.granular import material_lines, triangle_mesh

SPEED = 2.0
WALL_SPEED = 0.8
PHASES = 6


def _script(case, dt, every):
    r, m = case.ball_radius, case.material
    tau = every * dt
    lines = ["units si", "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
             "communicate single vel yes", "region domain block -0.05 0.05 -0.05 0.05 -0.01 0.06 units box",
             "create_box 2 domain", f"neighbor {r:.9g} bin", "neigh_modify delay 0"]
    lines += material_lines(m, m.friction, m.restitution, 2)
    lines += [f"timestep {dt:.12g}", "fix floor all mesh/surface file floor.stl type 2",
              "fix walls all wall/gran model hertz tangential history mesh n_meshes 1 meshes floor"]
    for k in range(PHASES):     # onset at 20 us + k tau / 6 (pairs) and 20.5 us + k tau / 6 (the floor)
        t_on = 20e-6 + k * tau / PHASES
        y = -0.04 + k * 3 * r
        half = r + 0.5 * SPEED * t_on
        lines += [f"create_atoms 1 single {-half:.12g} {y:.12g} 0.03 units box",
                  f"create_atoms 1 single {half:.12g} {y:.12g} 0.03 units box"]
        t_on += 0.5e-6
        lines.append(f"create_atoms 1 single 0.02 {y:.12g} {r + (1.2 + WALL_SPEED) * t_on:.12g} units box")
    lines += [f"set group all diameter {2 * r:.12g}", f"set group all density {m.density:.12g}"]
    for k in range(PHASES):
        a = 3 * k + 1
        lines += [f"set atom {a} vx {0.5 * SPEED}", f"set atom {a + 1} vx {-0.5 * SPEED}", f"set atom {a + 2} vz -1.2"]
    lines += ["fix integr all nve/sphere", f"fix lift all move/mesh mesh floor linear 0 0 {WALL_SPEED}",
              *im.sampling_lines(every), f"run {round(200e-6 / dt)}"]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module", params=[1, 2], ids=["demdt", "2x"])
def head_on(request, liggghts_available, tmp_path_factory):
    case = DrumCase()
    dt = 3.993e-6 * request.param
    every = max(1, round(case.impact_sample_interval / dt))
    tmp = tmp_path_factory.mktemp("impacts")
    a = 0.03
    triangle_mesh([[(-a, -0.045, 0), (a, -0.045, 0), (a, 0.045, 0)],
                   [(-a, -0.045, 0), (a, 0.045, 0), (-a, 0.045, 0)]]).write(str(tmp / "floor.stl"), "floor")
    proc = liggghts_available.run_input(_script(case, dt, every), str(tmp), timeout=120.0)
    assert proc.returncode == 0 and "ERROR" not in proc.stdout, proc.stdout[-2000:] + proc.stderr
    pairs = im.read_local_dump((tmp / im.PAIR_DUMP).read_text())
    walls = im.read_local_dump((tmp / im.WALL_DUMP).read_text())
    return request.param, case, dt, pairs, walls


@pytest.mark.engine
def test_columns_are_where_the_module_says(head_on):
    _, _, _, pairs, walls = head_on
    p = next(rows for _, rows in pairs if len(rows))
    assert set(p[:, 12].astype(int)) <= {1, 4, 7, 10, 13, 16} and np.all(p[:, 13] == p[:, 12] + 1)
    w = next(rows for _, rows in walls if len(rows))
    assert set(w[:, 14].astype(int)) <= {3, 6, 9, 12, 15, 18}
    assert np.allclose(w[:, 6:9], [0, 0, WALL_SPEED])              # the mesh's velocity at the contact
    assert np.allclose(w[:, 3:5], w[:, 0:2]) and np.all(w[:, 2] < w[:, 5])   # the contact point below the centre


@pytest.mark.engine
def test_head_on_energies_are_recovered(head_on):
    _, case, dt, pairs, walls = head_on
    found = im.find_impacts(pairs, walls, dt, *case.impact_laws())
    assert found.wall.sum() == PHASES and (~found.wall).sum() == PHASES
    mass = case.material.sphere_mass(case.ball_radius)
    exact = np.where(found.wall, 0.5 * mass * SPEED ** 2, 0.25 * mass * SPEED ** 2)
    error = np.abs(found.energy / exact - 1)
    assert error.max() < 1e-4, error


@pytest.mark.engine
def test_without_the_inversion_the_first_sample_is_low(head_on):
    """The reason for :func:`demdt.verify.impacts.onset_speed`: the first sample is up to a sample
    interval into the contact."""
    _, case, _, pairs, _ = head_on
    step0 = {}
    for step, rows in pairs:
        for row in rows:
            step0.setdefault(int(row[12]), (row[6] - row[9]))
    raw = 0.25 * case.material.sphere_mass(case.ball_radius) * np.array(list(step0.values())) ** 2
    exact = 0.25 * case.material.sphere_mass(case.ball_radius) * SPEED ** 2
    assert raw.min() / exact < 0.9
