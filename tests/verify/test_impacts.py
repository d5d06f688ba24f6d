"""The impact-energy estimator (demdt.verify.impacts) against hand-made contact lists.

* ``onset_speed`` against LIGGGHTS' velocity Verlet run forward from a known speed (any step from t_c/2.5
  to t_c/50, any phase of the onset within a step, any sample in the contact): recovered within 1e-12;
  and, at dt = t_c/4000, against the continuous Hertz contact (DOP853, rtol 1e-12) within 1e-3 (the
  kinetic-plus-elastic shortcut is > 8 % off there);
* ``find_impacts`` on a synthetic dump (LIGGGHTS' 16-column layout) with known onsets: a new pair, an
  enduring one, a pair present before the window, a pair that separates and touches again, a pair listed
  twice in one sample (one impact); a ball rolling over a facet edge (no new contact), the same ball
  hitting a lifter face (a new one), two facets touched at once (one impact), a moving wall (its
  velocity subtracted);
* the statistics of a hand list, the block bootstrap against sigma/sqrt(n) for independent events, the
  histogram, and bad inputs (the parameter named).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from demdt.errors import DemdtInputError
from demdt.laws.hertz import SQRT5
from demdt.model.pair import Pair
from demdt.model.presets import get_preset
from demdt.verify import impacts as im
from demdt.verify.drum import MAX_IMPACT_SAMPLES, DrumCase
from demdt.verify.stats import block_bootstrap

STEEL = get_preset("steel")
R = 0.004


def _laws(e=0.8):
    return (im.NormalLaw.of_pair(Pair.spheres(STEEL, R, restitution=e)),
            im.NormalLaw.of_pair(Pair.sphere_wall(STEEL, R, restitution=e)))


def _contact(law, v0):
    """The continuous contact from speed v0: (dense solution, contact time)."""
    c = SQRT5 * law.damping_ratio * math.sqrt(law.effective_mass * law.hertz_coefficient)

    def rhs(_t, u):
        d = max(u[0], 0.0)
        return (u[1], -(law.hertz_coefficient * d ** 1.5 + c * d ** 0.25 * u[1]) / law.effective_mass)

    def end(_t, u):
        return u[0]

    end.terminal, end.direction = True, -1
    t0 = 1e-12
    sol = solve_ivp(rhs, (t0, 1.0), (v0 * t0, v0), method="DOP853", rtol=1e-12, atol=1e-20, events=end,
                    dense_output=True)
    return sol.sol, float(sol.t_events[0][0])


def _verlet(law, v0, dt, phase, steps):
    """LIGGGHTS' velocity Verlet (fix nve/sphere) of the normal contact from speed v0, the gap closing
    ``phase`` of a step before step 1: (overlap, approach rate) at the end of step 1, ..., ``steps``."""
    c = SQRT5 * law.damping_ratio * math.sqrt(law.effective_mass * law.hertz_coefficient)
    d, w, f, out = -phase * dt * v0, v0, 0.0, []
    for _ in range(steps):
        half = w - 0.5 * dt * f / law.effective_mass
        d += dt * half
        f = law.hertz_coefficient * d ** 1.5 + c * d ** 0.25 * half if d > 0 else 0.0
        w = half - 0.5 * dt * f / law.effective_mass
        out.append((d, w))
    return np.array(out).T


@pytest.mark.parametrize("e", [0.8, 0.5, 0.95])
@pytest.mark.parametrize("wall", [False, True])
def test_onset_speed_inverts_the_engine_step(e, wall):
    law = _laws(e)[wall]
    for v0 in (0.01, 0.3, 2.24):
        _, tc = _contact(law, v0)
        for dt in (tc / 2.5, tc / 5, tc / 50):
            for phase in (0.0, 0.37, 0.999):
                d, w = _verlet(law, v0, dt, phase, max(1, int(0.9 * tc / dt)))
                inside = d > 0
                assert np.max(np.abs(im.onset_speed(d[inside], w[inside], law, dt) / v0 - 1)) < 1e-12


@pytest.mark.parametrize("wall", [False, True])
def test_onset_speed_tends_to_the_continuous_contact(wall):
    """With dt -> 0 the engine's step is the continuous law: DOP853 from v0, inverted at dt = t_c/4000."""
    law = _laws()[wall]
    v0 = 1.7
    sol, tc = _contact(law, v0)
    d, w = sol(np.linspace(0.01, 0.99, 40) * tc)
    assert np.max(np.abs(im.onset_speed(d, w, law, tc / 4000) / v0 - 1)) < 1e-3
    # what the shortcut "kinetic + elastic energy at the sample" gives at 0.4 t_c: 11 % low on average
    d4, w4 = sol(0.4 * tc)
    assert 0.5 * law.effective_mass * w4 ** 2 + 0.4 * law.hertz_coefficient * d4 ** 2.5 < 0.92 * law.energy(v0)


def test_onset_speed_of_a_touching_contact_is_its_rate():
    law = _laws()[0]
    assert np.allclose(im.onset_speed([0.0, -1e-9], [0.7, -0.2], law, 1e-6), [0.7, 0.2])


# ----------------------------------------------------------------------------- a synthetic dump
def _pair_row(i, j, xi, xj, vi, vj, delta):
    return [*xi, *xj, *vi, *vj, i, j, 0, delta]


def _wall_row(atom, tri, point, x, v_wall, v, delta):
    return [*point, *x, *v_wall, *v, 0, tri, atom, delta]


def _dump(snapshots):
    out = []
    for step, rows in snapshots:
        out += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ENTRIES", str(len(rows)),
                "ITEM: BOX BOUNDS ff ff ff", "-1 1", "-1 1", "-1 1",
                "ITEM: ENTRIES " + " ".join(f"c_x[{k}]" for k in range(1, 17))]
        out += [" ".join(f"{x:.17g}" for x in r) for r in rows]
    return "\n".join(out) + "\n"


DT = 1e-6
EVERY = 8


def _synthetic():
    """Ten samples (steps 0, 8, ..., 72) with known impacts; returns (pair text, wall text, expected)."""
    pair_law, wall_law = _laws()
    d, w = _verlet(pair_law, 1.3, DT, 0.3, 6)[:, -1]      # pair (1, 2) seen 6 steps after its onset
    dw, ww = _verlet(wall_law, 0.9, DT, 0.8, 8)[:, -1]    # ball 5 on the shell, 8 steps after its onset
    dl, wl = _verlet(wall_law, 0.25, DT, 0.1, 3)[:, -1]   # ball 5 then hits a lifter face (normal +x)
    n = np.array([1.0, 2.0, 2.0]) / 3.0              # the pair's normal, from ball 1 to ball 2
    x1 = np.array([0.01, 0.0, 0.0])
    x2 = x1 + (2 * R - d) * n
    pair = lambda dd, ww_: _pair_row(1, 2, x1, x1 + (2 * R - dd) * n, 0.5 * ww_ * n + [0, 0.3, 0], -0.5 * ww_ * n + [0, 0.3, 0], dd)
    enduring = _pair_row(3, 4, [0, 0, 0], [2 * R - 1e-6, 0, 0], [0, 0, 0], [0, 0, 0], 1e-6)
    x5 = np.array([0.0, 0.0, 0.05])
    down = np.array([0.0, 0.0, -1.0])                # the shell below ball 5
    tilt = np.array([math.sin(math.radians(7.5)), 0.0, -math.cos(math.radians(7.5))])
    v_wall = np.array([0.0, 0.0, 0.4])               # the wall moves up into the ball
    shell = lambda tri, nrm, dd, ww_: _wall_row(5, tri, x5 + (R - dd) * nrm, x5, v_wall, v_wall + ww_ * nrm, dd)
    lifter = _wall_row(5, 40, x5 + (R - dl) * np.array([1.0, 0, 0]), x5, [0, 0, 0], [wl, 0, 0], dl)
    pairs, walls = [], []
    for k in range(10):
        p, q = [enduring], []
        if k in (3, 4, 5, 8):                        # onset before sample 3; apart at 6, 7; again at 8
            p.append(pair(d, w) if k in (3, 8) else pair(2e-6, 0.1))
        if k == 3:                                   # listed twice (two MPI processes): one impact
            p.append(pair(d, w))
        if k >= 2:
            q.append(shell(10 if k < 4 else 11, down if k < 4 else tilt, dw if k == 2 else 1e-6, ww if k == 2 else 0.0))
        if k == 2:                                   # the neighbouring facet, 3 degrees off: the same contact
            q.append(shell(9, np.array([-math.sin(0.05), 0, -math.cos(0.05)]), dw, ww))
        if k == 6:
            q.append(lifter)
        pairs.append((k * EVERY, p))
        walls.append((k * EVERY, q))
    expected = [(2, True, wall_law.energy(0.9)), (3, False, pair_law.energy(1.3)), (6, True, wall_law.energy(0.25)),
                (8, False, pair_law.energy(1.3))]
    return _dump(pairs), _dump(walls), expected


def test_find_impacts_on_a_synthetic_dump():
    pair_text, wall_text, expected = _synthetic()
    found = im.find_impacts(im.read_local_dump(pair_text), im.read_local_dump(wall_text), DT, *_laws())
    assert found.samples == 10 and found.window == (0.0, 72 * DT) and found.sample_interval == pytest.approx(EVERY * DT)
    assert list(found.time) == [k * EVERY * DT for k, _, _ in expected]
    assert list(found.wall) == [w for _, w, _ in expected]
    assert np.allclose(found.energy, [e for _, _, e in expected], rtol=1e-12, atol=0)


def test_statistics_of_a_hand_list():
    e = np.array([1e-6, 2e-6, 3e-6, 4e-6, 1e-3, 5e-9])
    found = im.Impacts(time=np.linspace(0.01, 0.19, 6), energy=e, wall=np.zeros(6, dtype=bool), window=(0.0, 0.2),
                       sample_interval=1e-5, samples=20001)
    value, err, plateau = im.spectrum_statistics(found, 2.5e-6, floor=1e-8, blocks=8, resamples=200)
    kept = e[e > 1e-8]
    assert value["impact_rate"] == pytest.approx(5 / 0.2)
    assert value["impact_energy"] == pytest.approx(kept.mean())
    assert value["impact_e90"] == pytest.approx(np.percentile(kept, 90))
    assert value["impact_e99"] == pytest.approx(np.percentile(kept, 99))
    assert value["impact_fraction"] == pytest.approx(3 / 5)
    assert set(err) == set(im.SPECTRUM_OBSERVABLES) == set(plateau)
    assert all(math.isnan(s) for s in err.values()) and not any(plateau.values())     # 5 < MIN_IMPACTS
    many = im.Impacts(time=np.linspace(0.001, 0.199, 2000), energy=np.tile(e, 2000 // 6 + 1)[:2000],
                      wall=np.zeros(2000, dtype=bool), window=(0.0, 0.2), sample_interval=1e-5, samples=20001)
    value, err, plateau = im.spectrum_statistics(many, 2.5e-6, floor=1e-8, blocks=8, resamples=200)
    assert all(s > 0 for s in err.values())


def test_block_bootstrap_matches_sigma_over_root_n_for_independent_events():
    rng = np.random.default_rng(7)
    ratios = []
    for _ in range(30):
        x = rng.normal(size=2000)
        err = block_bootstrap(np.split(x, 20), lambda chosen: [np.concatenate(chosen).mean()], resamples=400, seed=1)
        ratios.append(err[0] / (1 / math.sqrt(2000)))
    # 20 blocks: each estimate is ~16 % uncertain; the mean of 30 within 8 % (and the bootstrap's
    # variance is low by (B - 1)/B = 0.95)
    assert 0.9 < np.mean(ratios) < 1.05


def test_histogram():
    found = im.Impacts(time=np.zeros(4), energy=np.array([1e-9, 1e-5, 2e-5, 1.0]),
                       wall=np.array([False, True, False, False]), window=(0.0, 0.1), sample_interval=1e-5,
                       samples=10001)
    h = im.histogram(found, [1e-6, 1e-5, 1e-4])
    assert h["counts_ball_ball"] == [0, 1] and h["counts_ball_wall"] == [0, 1]
    assert h["below"] == 1 and h["above"] == 1 and h["impacts"] == 4


def test_drum_sample_interval_is_the_same_simulated_time_at_every_step():
    case = DrumCase()
    tau = case.impact_sample_interval
    lo, hi = case.speed_range()
    assert 8e-6 < tau < 8.4e-6            # t_c = 20.5 us at 2.24 m/s, over 2.5
    for dt in (3.993e-6, 7.986e-6, 1.9965e-6):
        window, every = case._impact_steps(dt, round(0.6 / dt), round(0.0015 / dt))
        assert every * dt == pytest.approx(7.986e-6, rel=1e-3)
        assert window * dt == pytest.approx(0.1, rel=0.02)
    # a long run samples its last MAX_IMPACT_SAMPLES intervals only (from a multiple of the thermo interval)
    steps, thermo = round(20.0 / 4e-6), round(0.05 / 4e-6)
    window, every = case._impact_steps(4e-6, steps, thermo)
    assert (steps - window) % thermo == 0 and MAX_IMPACT_SAMPLES * every - thermo < window <= MAX_IMPACT_SAMPLES * every


# ----------------------------------------------------------------------------- bad inputs
def test_bad_inputs_name_the_parameter():
    pair_text, wall_text, _ = _synthetic()
    snaps = im.read_local_dump(pair_text)
    with pytest.raises(DemdtInputError, match="pair_snapshots"):
        im.find_impacts(snaps[:1], snaps[:1], DT, *_laws())
    with pytest.raises(DemdtInputError, match="wall_snapshots"):
        im.find_impacts(snaps, snaps[:-1], DT, *_laws())
    with pytest.raises(DemdtInputError, match="time_step"):
        im.find_impacts(snaps, snaps, -1.0, *_laws())
    with pytest.raises(DemdtInputError, match="16 columns"):
        im.read_local_dump(pair_text.replace("c_x[16]", ""), "pairs.dump")
    with pytest.raises(DemdtInputError, match="pairs.dump: line 1"):
        im.read_local_dump("garbage\n", "pairs.dump")
    with pytest.raises(DemdtInputError, match="edges"):
        im.histogram(im.find_impacts(snaps, snaps, DT, *_laws()), [1.0])
    with pytest.raises(DemdtInputError, match="blocks"):
        im.spectrum_statistics(im.find_impacts(snaps, snaps, DT, *_laws()), 1.0, blocks=4)
    with pytest.raises(DemdtInputError, match="threshold"):
        im.spectrum_statistics(im.find_impacts(snaps, snaps, DT, *_laws()), -1.0)
    with pytest.raises(DemdtInputError, match="blocks"):
        block_bootstrap([np.zeros(3)], np.mean)
    with pytest.raises(DemdtInputError, match="resamples"):
        block_bootstrap([np.zeros(3), np.zeros(3)], np.mean, resamples=1)
    with pytest.raises(DemdtInputError, match="impact_window"):
        DrumCase(impact_window=0.9)
    with pytest.raises(DemdtInputError, match="impact_window.*gives 0 contact samples"):
        DrumCase(impact_window=1e-6).script(4e-6, 0.6, 0.0015)



def test_a_snapshot_cut_short_ends_the_list():
    pair_text, _, _ = _synthetic()
    whole = im.read_local_dump(pair_text)
    cut = im.read_local_dump(pair_text.rsplit("\n", 2)[0] + "\n")
    assert len(cut) == len(whole) - 1


def test_a_bad_entry_is_named():
    pair_text, _, _ = _synthetic()
    lines = pair_text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ENTRIES")) + 1
    lines[k] = lines[k].replace(lines[k].split()[3], "nan?", 1)
    with pytest.raises(DemdtInputError, match="pairs.dump: entry 1"):
        im.read_local_dump("\n".join(lines) + "\n", "pairs.dump")
