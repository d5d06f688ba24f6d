"""Block statistics of a time series: the mean over the steady-state window and its standard error.

The standard error comes from the blocking method of Flyvbjerg & Petersen (J. Chem. Phys. 91 (1989)
461): the window's samples are averaged in pairs again and again (block size 1, 2, 4, ...). At each level
with n_b blocks of means m_i the variance of the overall mean is estimated as
    s2 = sum (m_i - m)^2 / (n_b (n_b - 1)),  with its own standard error  s2 · sqrt(2 / (n_b - 1)).
For correlated samples s2 rises with the block size until the blocks are longer than the correlation
time, then it stays flat (within its error). The plateau chosen here is the first level k beyond which
no level rises by more than twice its own error (s2_j <= s2_k + 2 err_j for every j > k), among the levels with
at least ``min_blocks`` blocks (requiring every later level, not only the next, keeps one low fluctuation
of the next level from ending the search too early). If only the last level qualifies it is used and
``plateau`` is False: the window is too short for the correlation time and the error bar is a lower bound.
A sample left over when the count is odd is dropped at that level (the earliest one).

Events that are not a series (the impacts of a spectrum: :mod:`demdt.verify.impacts`) get their standard
errors from a bootstrap over time blocks instead (:func:`block_bootstrap`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demdt.errors import DemdtInputError, check_real

DEFAULT_STARTUP_FRACTION = 0.3
"""The share of the run dropped as start-up before the steady-state window."""

MIN_BLOCKS = 16
"""The fewest blocks a blocking level may have to count (its error estimate is then ~35 %)."""


@dataclass(frozen=True)
class BlockLevel:
    block_size: int          # samples per block
    n_blocks: int
    variance_of_mean: float  # s2 at this level
    error: float             # the standard error of s2


@dataclass(frozen=True)
class BlockStats:
    """The window mean of a series, its standard error, and how they were found.

    window : (first, last) time of the window (s), or sample indices when no times were given.
    n_samples : samples in the window; block_size, n_blocks : the chosen level; plateau : whether
    the blocking estimate reached a plateau (see the module docstring); levels : every level."""

    mean: float
    stderr: float
    n_blocks: int
    block_size: int
    window: tuple[float, float]
    n_samples: int
    plateau: bool
    levels: tuple[BlockLevel, ...]

    def to_dict(self) -> dict:
        return {"mean": self.mean, "stderr": self.stderr, "n_blocks": self.n_blocks,
                "block_size": self.block_size, "window": list(self.window), "n_samples": self.n_samples,
                "plateau": self.plateau}


def blocking_levels(x: np.ndarray) -> list[BlockLevel]:
    """The Flyvbjerg–Petersen levels of ``x`` down to 2 blocks."""
    levels, size = [], 1
    m = np.asarray(x, dtype=float)
    while len(m) >= 2:
        n = len(m)
        s2 = float(np.var(m, ddof=1) / n)
        levels.append(BlockLevel(size, n, s2, s2 * math.sqrt(2.0 / (n - 1))))
        m = m[n % 2:]                     # drop the earliest sample when odd
        m = 0.5 * (m[0::2] + m[1::2])
        size *= 2
    return levels


def block_average(values, times=None, *, startup_fraction: float = DEFAULT_STARTUP_FRACTION,
                  min_blocks: int = MIN_BLOCKS) -> BlockStats:
    """Mean and blocking standard error of ``values`` after dropping the first ``startup_fraction``
    of the samples (a fraction of the run's samples; with equally spaced samples, of its time)."""
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise DemdtInputError("values", f"array of shape {x.shape}", "expected a 1-D series")
    if not np.all(np.isfinite(x)):
        raise DemdtInputError("values", "a series with nan or inf", "expected finite values")
    f = check_real("startup_fraction", startup_fraction, low=0.0, high=1.0, low_open=False, high_open=True)
    if isinstance(min_blocks, bool) or not isinstance(min_blocks, int) or min_blocks < 2:
        raise DemdtInputError("min_blocks", min_blocks, "expected an integer >= 2")
    start = int(math.floor(f * len(x)))
    w = x[start:]
    if len(w) < 2 * min_blocks:
        raise DemdtInputError("values", f"{len(w)} samples in the window",
                              f"need at least {2 * min_blocks} (min_blocks = {min_blocks}, twice over)")
    if times is None:
        window = (float(start), float(len(x) - 1))
    else:
        t = np.asarray(times, dtype=float)
        if t.shape != x.shape:
            raise DemdtInputError("times", f"array of shape {t.shape}", f"expected the shape of values {x.shape}")
        window = (float(t[start]), float(t[-1]))
    levels = [lv for lv in blocking_levels(w) if lv.n_blocks >= min_blocks]
    chosen, plateau = levels[-1], False
    for k, a in enumerate(levels[:-1]):
        if all(b.variance_of_mean <= a.variance_of_mean + b.error for b in levels[k + 1:k + 3]):
            chosen, plateau = a, True
            break
    return BlockStats(mean=float(np.mean(w)), stderr=math.sqrt(chosen.variance_of_mean),
                      n_blocks=chosen.n_blocks, block_size=chosen.block_size, window=window,
                      n_samples=len(w), plateau=plateau, levels=tuple(levels))


def difference_in_sigma(a: BlockStats, b: BlockStats) -> float:
    """(a.mean - b.mean) / sqrt(a.stderr^2 + b.stderr^2): the difference in combined standard errors."""
    s = math.hypot(a.stderr, b.stderr)
    return (a.mean - b.mean) / s if s > 0 else (0.0 if a.mean == b.mean else math.copysign(math.inf, a.mean - b.mean))


def block_bootstrap(blocks, statistic, *, resamples: int = 1000, seed: int = 0) -> np.ndarray:
    """Standard errors of ``statistic`` by a bootstrap over time blocks (Kuensch, Ann. Stat. 17 (1989) 1217;
    non-overlapping blocks, Carlstein 1986): ``blocks`` is a list of B blocks (each a time block's
    data, e.g. an array of events); each of ``resamples`` replicates draws B blocks with replacement,
    ``statistic(list of chosen blocks)`` -> array of values; the standard error of each value is the
    replicates' standard deviation (ddof 1; NaN values of a replicate are left out). Blocks longer than
    the data's correlation time make the replicates independent draws; shorter ones make the error a
    lower bound. ``seed`` fixes the draws (``numpy.random.default_rng``)."""
    b = list(blocks)
    if len(b) < 2:
        raise DemdtInputError("blocks", len(b), "expected at least 2 time blocks")
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 2:
        raise DemdtInputError("resamples", resamples, "expected an integer >= 2")
    rng = np.random.default_rng(seed)
    reps = np.array([np.asarray(statistic([b[i] for i in rng.integers(0, len(b), len(b))]), dtype=float)
                     for _ in range(resamples)])
    with np.errstate(invalid="ignore"):
        return np.array([np.std(col[np.isfinite(col)], ddof=1) if np.sum(np.isfinite(col)) > 1 else math.nan
                         for col in np.atleast_2d(reps.T)])
