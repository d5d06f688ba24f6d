"""The impact-energy spectrum of a LIGGGHTS run, from its per-contact output (issue 10, the drum case).

What is sampled. ``compute pair/gran/local`` and ``compute wall/gran/local`` with the keywords
``pos vel id delta`` (:data:`LOCAL_KEYWORDS`), written by ``dump local`` every ``k`` steps during a window
at the end of the run (:func:`sampling_lines`). What LIGGGHTS 3.8.0 writes (checked
by running it, tests/verify/test_impacts_liggghts.py), 16 columns per contact:

* ball–ball: x_i (3), x_j (3), v_i (3), v_j (3), id_i, id_j, a periodic flag, overlap delta (m);
* ball–wall (mesh walls only): the contact point on the wall (3), x_i (3), the wall's velocity at the
  contact point (3: a moving mesh's own velocity), v_i (3), the mesh's index, the triangle's id, id_i,
  overlap delta (m).

The sample interval tau_s is a simulated time, the same at every step of a ladder (rounded to a whole
number of steps, at least one), shorter than the shortest contact: a collision lasts at least one
interval, so none falls between two samples.

What an impact is (:func:`find_impacts`). A ball–ball impact is a pair (id_i, id_j) in contact in a
sample and not in the previous one. A ball–wall impact is a wall contact of a ball whose normal is more
than :data:`WALL_SAME_CONTACT_DEGREES` from every normal of the ball's wall contacts in the previous
sample and from the ball's other new wall contacts in the same sample: a ball rolling over the edge
between two shell facets (7.5 degrees apart) keeps its contact, a ball hitting a lifter face while on the
shell (90 degrees) makes a new one. Contacts present at the window's first sample began before it and
are not counted.

Its energy. At the first sample of a contact, the overlap delta and the normal approach rate w
(ball–ball: (v_i - v_j) . n with n = (x_j - x_i)/|x_j - x_i|; ball–wall: (v_i - v_wall) . n with n from
x_i to the contact point; positive while approaching) are known, but the contact began up to tau_s
before and has already taken energy out of the normal motion. The onset speed v0 is found by running the
contact back, step by step, through LIGGGHTS' own velocity Verlet and Hertz normal law with its damping
(:func:`onset_speed`; the law of :mod:`demdt.laws.hertz`, F = k_H delta^(3/2) + c_H delta^(1/4) w) until
the overlap is gone: v0 is the approach speed of the step that closed the gap, the speed before any
contact force acted. The impact energy is E = 1/2 m* v0^2 (ball–wall: m* = m of the ball, the wall's own
velocity subtracted).

Bias. The backward run is the engine's step inverted, so for an isolated head-on contact it returns the
approach speed to the dump's precision (6 digits; in LIGGGHTS within 1e-4 at demdt's step and twice it,
measured 8e-6 and 1.4e-6), at any step and any sample phase: the estimator itself does not depend on dt. What it leaves
out: (i) other forces on the two bodies between onset and sample (gravity, g tau_s ~ 1e-4 m/s; the other
contacts of a ball in the bed); (ii) a pair that separates and touches again within one interval is one
impact; (iii) the normal law alone is inverted: friction and rolling do not enter it (LIGGGHTS' normal
force does not depend on them). Without the backward run, 1/2 m* w^2 of the first sample is low by up to
100 % (a sample near the largest compression); 1/2 m* w^2 + 2/5 k_H delta^(5/2) (kinetic plus elastic
energy) still by 11 % on average at tau_s = 0.4 t_c and e = 0.8 (the dashpot's early work).

Statistics (:func:`spectrum_statistics`): the impact rate, the mean energy, the upper percentiles E90 and
E99, and the fraction of impacts above a threshold, each with a standard error from a bootstrap over time
blocks of the window (:func:`demdt.verify.stats.block_bootstrap`) and whether it reached a plateau.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demdt.errors import DemdtInputError, check_real
from demdt.laws._damping import damping_ratio_from_restitution
from demdt.laws.hertz import SQRT5, hertz_coefficient
from demdt.model.pair import Pair
from demdt.verify.packing import LOCAL_KEYWORD_WIDTHS
from demdt.verify.stats import block_bootstrap

LOCAL_KEYWORDS = ("pos", "vel", "id", "delta")
"""The keywords of the two local computes; columns in LIGGGHTS' order (:data:`LOCAL_KEYWORD_WIDTHS`)."""
N_COLUMNS = sum(LOCAL_KEYWORD_WIDTHS[k] for k in LOCAL_KEYWORDS)
_POS, _VEL, _ID, _DELTA = 0, 6, 12, 15
PAIR_COMPUTE, WALL_COMPUTE = "imp", "imw"
PAIR_DUMP, WALL_DUMP = "pairs.dump", "walls.dump"
NEXT_DUMP = "impact_next"
WALL_SAME_CONTACT_DEGREES = 30.0
"""Two wall contacts of one ball whose normals are closer than this are the same contact (see the module doc)."""
PERCENTILES = (90.0, 99.0)
BLOCKS = 20
"""Time blocks of the bootstrap."""
RESAMPLES = 1000
"""Bootstrap replicates."""
MIN_IMPACTS = 200
"""Fewer impacts (above the floor) than this in a window give no standard errors (NaN: compared in per cent
only): ten a block on average, and E99 needs a hundred."""


# ----------------------------------------------------------------------------- the script's lines
def sampling_lines(every: int, start: int = 0) -> list[str]:
    """The two local computes and their ``dump local`` into :data:`PAIR_DUMP` and :data:`WALL_DUMP`, every
    ``every`` steps from step ``start`` on, within the one ``run`` that follows: ``dump_modify every`` an
    equal-style variable giving the next dump's step (start + (step >= start) (step + every - start)), so
    the run need not be split (a second ``run`` rebuilds the neighbour lists, which changes the order of the
    force sums and so, the dynamics being chaotic, the trajectory). The computes cost nothing between dumps."""
    every, start = int(every), int(start)
    kw = " ".join(LOCAL_KEYWORDS)
    out = [f"compute {PAIR_COMPUTE} all pair/gran/local {kw}", f"compute {WALL_COMPUTE} all wall/gran/local {kw}",
           f"variable {NEXT_DUMP} equal {start}+(step>={start})*(step+{every}-{start})"]
    for name, compute, file in (("impd_p", PAIR_COMPUTE, PAIR_DUMP), ("impd_w", WALL_COMPUTE, WALL_DUMP)):
        cols = " ".join(f"c_{compute}[{k}]" for k in range(1, N_COLUMNS + 1))
        out += [f"dump {name} all local {every} {file} {cols}", f"dump_modify {name} every v_{NEXT_DUMP} flush no"]
    return out


# ----------------------------------------------------------------------------- reading
def read_local_dump(text: str, source: str = "local dump") -> list[tuple[int, np.ndarray]]:
    """Every snapshot of a ``dump local`` of :data:`N_COLUMNS` columns: [(timestep, rows (n, 16))], in order.
    A snapshot cut short (the run stopped while writing) ends the list. Errors name ``source``."""
    lines = text.splitlines()
    k, n, heads, body = 0, len(lines), [], []
    while k < n:
        if lines[k] != "ITEM: TIMESTEP":
            raise DemdtInputError(f"{source}: line {k + 1}", lines[k][:40], "expected ITEM: TIMESTEP")
        try:
            step, count = int(lines[k + 1]), int(lines[k + 3])
            head = lines[k + 8]
        except (IndexError, ValueError):
            break
        if not head.startswith("ITEM: ENTRIES") or len(head.split()) - 2 != N_COLUMNS:
            raise DemdtInputError(f"{source}: line {k + 9}", head[:40],
                                  f"expected ITEM: ENTRIES with {N_COLUMNS} columns ({' '.join(LOCAL_KEYWORDS)})")
        if k + 9 + count > n:
            break
        heads.append((step, count))
        body += lines[k + 9:k + 9 + count]
        k += 9 + count
    try:
        values = np.array(" ".join(body).split(), dtype=float)
    except ValueError:
        values = None
    if values is None or len(values) != N_COLUMNS * len(body):
        bad = next(i for i, ln in enumerate(body) if not _numbers(ln))
        raise DemdtInputError(f"{source}: entry {bad + 1}", body[bad][:40], f"expected {N_COLUMNS} numbers")
    rows = values.reshape(len(body), N_COLUMNS)
    out, start = [], 0
    for step, count in heads:
        out.append((step, rows[start:start + count]))
        start += count
    return out


def _numbers(line: str) -> bool:
    """Whether ``line`` holds :data:`N_COLUMNS` numbers."""
    try:
        return len([float(w) for w in line.split()]) == N_COLUMNS
    except ValueError:
        return False


# ----------------------------------------------------------------------------- the onset speed
@dataclass(frozen=True)
class NormalLaw:
    """The Hertz normal law of one kind of contact: m* (kg), k_H = 4/3 E* sqrt(R*) (N/m^(3/2)), zeta."""

    effective_mass: float
    hertz_coefficient: float
    damping_ratio: float

    @classmethod
    def of_pair(cls, pair: Pair) -> "NormalLaw":
        return cls(pair.effective_mass, hertz_coefficient(pair.effective_youngs_modulus, pair.effective_radius),
                   damping_ratio_from_restitution(pair.restitution))

    def energy(self, speed):
        """1/2 m* v^2, J."""
        return 0.5 * self.effective_mass * np.asarray(speed, dtype=float) ** 2


MAX_BACK_STEPS = 100_000
"""The most steps :func:`onset_speed` runs a contact back (a contact seen that late is not an impact onset)."""


def onset_speed(overlap, approach_rate, law: NormalLaw, time_step: float) -> np.ndarray:
    """The normal speed v0 (m/s) before the onset of contacts seen at the end of a step with ``overlap``
    delta_n (m) and normal ``approach_rate`` w_n (m/s, positive approaching), found by running LIGGGHTS'
    velocity Verlet back to delta <= 0 (module doc). delta_n <= 0 gives |w_n|.

    The step (``fix nve/sphere``): w_(k-1/2) = w_(k-1) - dt/2 F_(k-1)/m*, delta_k = delta_(k-1) + dt w_(k-1/2),
    F_k = k_H delta_k^(3/2) + c_H delta_k^(1/4) w_(k-1/2) (the force is computed after the half kick),
    w_k = w_(k-1/2) - dt/2 F_k/m*. Backwards, w_(n-1/2) = (w_n + dt/2 k_H delta_n^(3/2)/m*) /
    (1 - dt/2 c_H delta_n^(1/4)/m*), then w_(k-1/2) = (w_(k+1/2) + dt k_H delta_k^(3/2)/m*) /
    (1 - dt c_H delta_k^(1/4)/m*) with delta_k = delta_(k+1) - dt w_(k+1/2), until delta_k <= 0 (or below
    1e-9 of a step's travel: rounding): v0 is the w_(k+1/2) that closed the gap. NaN for a contact not
    closed within :data:`MAX_BACK_STEPS`."""
    dt = check_real("time_step", time_step, low=0.0)
    d = np.array(np.atleast_1d(overlap), dtype=float)
    w = np.array(np.atleast_1d(approach_rate), dtype=float)
    if d.shape != w.shape:
        raise DemdtInputError("approach_rate", f"shape {w.shape}", f"expected the shape of overlap {d.shape}")
    m, k = law.effective_mass, law.hertz_coefficient
    c = SQRT5 * law.damping_ratio * math.sqrt(m * k)
    v0 = np.abs(w)
    live = d > 0.0
    dp = np.where(live, d, 0.0)
    w = np.where(live, (w + 0.5 * dt * k * dp ** 1.5 / m) / (1.0 - 0.5 * dt * c * dp ** 0.25 / m), w)
    for _ in range(MAX_BACK_STEPS):
        if not live.any():
            break
        d_prev = d - dt * w
        done = live & (d_prev <= 1e-9 * dt * np.abs(w))     # a rounding-level overlap is none (delta^(1/4))
        v0[done] = np.abs(w[done])
        live &= ~done
        d = np.where(live, d_prev, 0.0)
        w = np.where(live, (w + dt * k * d ** 1.5 / m) / (1.0 - dt * c * d ** 0.25 / m), w)
    v0[live] = math.nan
    return v0


# ----------------------------------------------------------------------------- impacts
@dataclass(frozen=True)
class Impacts:
    """The impacts found in a sampled window (SI).

    time : s, the sample at which each was first seen; energy : J; wall : True for ball–wall;
    window : (first, last) sample time, s (impacts are counted in (first, last]);
    sample_interval : s; samples : the number of samples."""

    time: np.ndarray
    energy: np.ndarray
    wall: np.ndarray
    window: tuple[float, float]
    sample_interval: float
    samples: int

    @property
    def duration(self) -> float:
        return self.window[1] - self.window[0]


def _pair_new(prev: np.ndarray, rows: np.ndarray):
    """(this sample's pair keys, which rows are new): a key is min(id) * 2^32 + max(id); a pair listed twice
    in one sample (a pair across two MPI processes with ``newton off``) is new once."""
    ids = rows[:, _ID:_ID + 2].astype(np.int64)
    keys = ids.min(axis=1) * (1 << 32) + ids.max(axis=1)
    first = np.zeros(len(keys), dtype=bool)
    first[np.unique(keys, return_index=True)[1]] = True
    return keys, first & ~np.isin(keys, prev)


def _wall_new(prev: tuple, rows: np.ndarray, cos_same: float):
    """(this sample's (atoms, normals), which rows are new, the normals): a row is new unless a wall
    contact of its ball in the previous sample, or an earlier row of its ball in this one, has a normal
    within the angle whose cosine is ``cos_same``."""
    atoms = rows[:, _ID + 2].astype(np.int64)
    n = rows[:, _POS:_POS + 3] - rows[:, _POS + 3:_POS + 6]
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    prev_atoms, prev_n = prev
    kept = ((atoms[:, None] == prev_atoms[None, :]) & (n @ prev_n.T >= cos_same)).any(axis=1)
    earlier = np.tri(len(atoms), k=-1, dtype=bool)
    dup = (earlier & (atoms[:, None] == atoms[None, :]) & (n @ n.T >= cos_same)).any(axis=1)
    return (atoms, n), ~(kept | dup), n


def find_impacts(pair_snapshots, wall_snapshots, time_step: float, pair_law: NormalLaw,
                 wall_law: NormalLaw) -> Impacts:
    """The impacts (module doc) of the snapshots of :func:`read_local_dump` (ball–ball, ball–wall; the
    same timesteps in both) of a run at ``time_step`` (s); the laws give m*, k_H and zeta of each kind."""
    dt = check_real("time_step", time_step, low=0.0)
    steps = [s for s, _ in pair_snapshots]
    if steps != [s for s, _ in wall_snapshots]:
        raise DemdtInputError("wall_snapshots", f"{len(wall_snapshots)} snapshots",
                              f"expected the timesteps of the {len(pair_snapshots)} ball-ball snapshots")
    if len(steps) < 2 or any(b <= a for a, b in zip(steps, steps[1:])):
        raise DemdtInputError("pair_snapshots", f"{len(steps)} snapshots", "expected at least 2, in increasing steps")
    cos_same = math.cos(math.radians(WALL_SAME_CONTACT_DEGREES))
    seen = {False: [], True: []}                 # wall? -> [(step, overlaps, approach rates)]
    prev_pairs, prev_walls = np.zeros(0, dtype=np.int64), (np.zeros(0, dtype=np.int64), np.zeros((0, 3)))
    for k, ((step, p), (_, w)) in enumerate(zip(pair_snapshots, wall_snapshots)):
        prev_pairs, new_p = _pair_new(prev_pairs, p)
        prev_walls, new_w, n_w = _wall_new(prev_walls, w, cos_same)
        if k == 0:
            continue
        if new_p.any():
            q = p[new_p]
            d = q[:, _POS + 3:_POS + 6] - q[:, _POS:_POS + 3]
            n = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
            rate = np.einsum("ij,ij->i", q[:, _VEL:_VEL + 3] - q[:, _VEL + 3:_VEL + 6], n)
            seen[False].append((np.full(len(q), step), q[:, _DELTA], rate))
        if new_w.any():
            q = w[new_w]
            rate = np.einsum("ij,ij->i", q[:, _VEL + 3:_VEL + 6] - q[:, _VEL:_VEL + 3], n_w[new_w])
            seen[True].append((np.full(len(q), step), q[:, _DELTA], rate))
    times, energies, walls = [], [], []
    for wall, law in ((False, pair_law), (True, wall_law)):
        if seen[wall]:
            step, delta, rate = (np.concatenate(x) for x in zip(*seen[wall]))
            times.append(step * dt)
            energies.append(law.energy(onset_speed(delta, rate, law, dt)))
            walls.append(np.full(len(step), wall))
    cat = lambda parts, kind: np.concatenate(parts) if parts else np.zeros(0, dtype=kind)
    order = np.argsort(cat(times, float), kind="stable")
    return Impacts(time=cat(times, float)[order], energy=cat(energies, float)[order], wall=cat(walls, bool)[order],
                   window=(steps[0] * dt, steps[-1] * dt), sample_interval=float(np.median(np.diff(steps))) * dt,
                   samples=len(steps))


# ----------------------------------------------------------------------------- statistics
SPECTRUM_OBSERVABLES = {
    "impact_rate": "impacts (ball-ball and ball-wall) per second, 1/s",
    "impact_energy": "mean impact energy 1/2 m* v0^2 (v0 the normal speed at a contact's onset), J",
    "impact_e90": "90th percentile of the impact energy, J",
    "impact_e99": "99th percentile of the impact energy, J",
    "impact_fraction": "fraction of impacts above the case's energy threshold",
}
"""The scalar observables of a spectrum (:func:`spectrum_statistics`)."""


def _statistics(energy: np.ndarray, duration: float, threshold: float) -> np.ndarray:
    if len(energy) == 0:
        return np.array([0.0, math.nan, math.nan, math.nan, math.nan])
    q90, q99 = np.percentile(energy, PERCENTILES)
    return np.array([len(energy) / duration, float(np.mean(energy)), q90, q99, float(np.mean(energy > threshold))])


def spectrum_statistics(impacts: Impacts, threshold: float, *, floor: float = 0.0, blocks: int = BLOCKS,
                        resamples: int = RESAMPLES, seed: int = 0) -> tuple[dict, dict, dict]:
    """({name: value}, {name: standard error}, {name: plateau}) of :data:`SPECTRUM_OBSERVABLES` over the
    impacts above ``floor`` (J); ``threshold`` (J) for ``impact_fraction``.

    The standard errors: a bootstrap over ``blocks`` equal time blocks of the window
    (:func:`demdt.verify.stats.block_bootstrap`). ``plateau``: whether the error with half as many blocks,
    each twice as long, is no larger than it plus its own uncertainty, 1/sqrt(2 (blocks/2 - 1)) of it (the
    standard error of a standard deviation from blocks/2 values); if not, the error still grows with the
    block length, the blocks are shorter than the correlation time and the error is a lower bound. Below
    :data:`MIN_IMPACTS` impacts the errors are NaN and ``plateau`` False."""
    thr = check_real("threshold", threshold, low=0.0)
    low = check_real("floor", floor, low=0.0, low_open=False)
    if isinstance(blocks, bool) or not isinstance(blocks, int) or blocks < 8:
        raise DemdtInputError("blocks", blocks, "expected an integer >= 8 (the plateau check halves it)")
    keep = impacts.energy > low
    e, t = impacts.energy[keep], impacts.time[keep]
    t0, t1 = impacts.window
    duration = impacts.duration

    def errors(n_blocks):
        edges = np.linspace(t0, t1, n_blocks + 1)
        which = np.clip(np.searchsorted(edges, t, side="left") - 1, 0, n_blocks - 1)
        return block_bootstrap([e[which == b] for b in range(n_blocks)],
                               lambda chosen: _statistics(np.concatenate(chosen), duration, thr),
                               resamples=resamples, seed=seed)

    value = _statistics(e, duration, thr)
    names = tuple(SPECTRUM_OBSERVABLES)
    if len(e) < MIN_IMPACTS:
        return (dict(zip(names, map(float, value))), dict.fromkeys(names, math.nan), dict.fromkeys(names, False))
    err, longer = errors(blocks), errors(blocks // 2)
    with np.errstate(invalid="ignore"):
        plateau = longer <= err * (1.0 + 1.0 / math.sqrt(2.0 * (blocks // 2 - 1)))
    return (dict(zip(names, map(float, value))), dict(zip(names, map(float, err))),
            dict(zip(names, map(bool, plateau))))


def histogram(impacts: Impacts, edges) -> dict:
    """The spectrum as a histogram: ``edges`` (J, increasing), ``counts`` per bin (ball-ball and
    ball-wall), ``rate_per_s`` (counts / window duration), plus ``below`` and ``above`` the edges."""
    ed = np.asarray(edges, dtype=float)
    if ed.ndim != 1 or len(ed) < 2 or np.any(np.diff(ed) <= 0):
        raise DemdtInputError("edges", edges, "expected at least two increasing energies")
    out = {"edges_J": ed.tolist(), "window_s": list(impacts.window), "sample_interval_s": impacts.sample_interval,
           "impacts": int(len(impacts.energy))}
    for kind, sel in (("ball_ball", ~impacts.wall), ("ball_wall", impacts.wall)):
        out[f"counts_{kind}"] = np.histogram(impacts.energy[sel], ed)[0].astype(int).tolist()
    out["below"] = int(np.sum(impacts.energy < ed[0]))
    out["above"] = int(np.sum(impacts.energy >= ed[-1]))
    return out
