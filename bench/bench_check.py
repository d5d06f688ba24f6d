"""Benchmark of ``demdt check`` with the impact-angle axis and the script's friction (issue 9). A
script that prints figures, not a test.

    python bench/bench_check.py [--repeats 5] [--spin]

Measured in one warm process (numba's cache warm, one untimed call first), medians / min / max of
``--repeats`` calls of :func:`demdt.liggghts.check.check_script`:
  1. tests/liggghts/scripts/cases/20classes.in (20 size classes, 230 contacts) with the defaults
     (0-80 deg x 9 angles, restitution, 5 speeds, 24 phases), and ``impact_angle=0`` (the head-on
     check of before: the baseline, same run);
  2. examples/liggghts/ball_mill.liggghts, the same two;
  3. ``--spin``: base.in and ball_mill.liggghts with ``metric="restitution,spin"`` (each similarity
     group is one oblique recommend; docs/check.md, "Impact angles and friction"), once each.
Target (docs/check.md): 20 size classes answer in a few seconds warm.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from demdt.liggghts.check import check_script  # noqa: E402

SCRIPTS = {"20classes.in": ROOT / "tests" / "liggghts" / "scripts" / "cases" / "20classes.in",
           "ball_mill.liggghts": ROOT / "examples" / "liggghts" / "ball_mill.liggghts",
           "base.in": ROOT / "tests" / "liggghts" / "scripts" / "cases" / "base.in"}


def timed(repeats, **kw):
    check_script(**kw)  # warm: compile or load numba's cache
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = check_script(**kw)
        out.append(time.perf_counter() - t0)
    return out, r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--spin", action="store_true", help="also time a tangential metric (slow)")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'default')}")
    print(f"{'script':<20} {'question':<36} {'contacts':>8} {'median s':>9} {'min':>7} {'max':>7}")
    for name in ("20classes.in", "ball_mill.liggghts"):
        base = None
        for label, kw in (("head-on (impact_angle=0), baseline", dict(impact_angle=0)),
                          ("default (0-80 deg x 9, restitution)", {})):
            times, r = timed(a.repeats, path=SCRIPTS[name], **kw)
            med = statistics.median(times)
            ratio = "" if base is None else f"  x{med / base:.2f} the baseline"
            base = med if base is None else base
            print(f"{name:<20} {label:<36} {len(r.contacts):>8} {med:>9.3f} {min(times):>7.3f} "
                  f"{max(times):>7.3f}{ratio}")
    if a.spin:
        for name in ("base.in", "ball_mill.liggghts"):
            times, r = timed(1, path=SCRIPTS[name], metric="restitution,spin")
            print(f"{name:<20} {'--metric restitution,spin':<36} {len(r.contacts):>8} {times[0]:>9.3f}")


if __name__ == "__main__":
    main()
