"""The batch kernel's entry points, and the lane loops they call, contain no parfor.

They are compiled with ``parallel=True`` only for the code numba's parallel pipeline makes of the
loop nest (docs/benchmarks.md); the threads are demdt's own. A whole-array operation in the kernel
(``np.zeros``, ``s[:, j] = 0.0``) becomes a parfor there, and each one is a launch of numba's
threading layer (TBB) from inside demdt's threads, per call and per padding lane: that made
tests/test_advisor.py take 303 s instead of ~15 s (the many small ``collide()`` calls of the
advisor). The lane loops (``_lanes_headon``, ``_lanes_oblique``, ``_lanes_turning``) are compiled with
``parallel=True`` too, as functions of their own, so each is checked as well. The cached kernels carry
no diagnostics, so this compiles fresh copies (slow).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from demdt.kernels import batch
from demdt.kernels.jit import OPTIONS
from demdt.kernels.state import NINIT, NOUT_FLOAT, NOUT_INT, NPARAM, NSTATE


@pytest.mark.slow
@pytest.mark.parametrize("entry", ["_run_groups_headon", "_run_groups_oblique", "_run_groups_turning"])
def test_batch_entry_points_have_no_parfor(entry):
    fresh = numba.njit(nogil=True, parallel=True, **dict(OPTIONS, cache=False))(getattr(batch, entry).py_func)
    n = 3
    args = (1, 2, False, np.arange(n, dtype=np.int64), np.ones((NPARAM, n)), np.ones((NINIT, n)),
            np.ones(n, np.int64), np.empty((NOUT_FLOAT, n)), np.empty((NOUT_INT, n), np.int64), np.empty((NINIT, n)))
    _assert_no_parfor(fresh, batch.kernel_signature(*args))


def _assert_no_parfor(fresh, signature):
    with pytest.warns(numba.NumbaPerformanceWarning, match="no transformation for parallel execution"):
        fresh.compile(signature)
    (cres,) = fresh.overloads.values()
    diagnostics = cres.metadata["parfor_diagnostics"]
    assert diagnostics.initial_parfors == [] and diagnostics.count_parfors() == 0


@pytest.mark.slow
@pytest.mark.parametrize("lanes", ["_lanes_headon", "_lanes_oblique", "_lanes_turning"])
def test_lane_loops_have_no_parfor(lanes):
    # the types _groups calls them with: law and integrator codes, no_tension, the lane blocks it
    # allocates (C arrays of LANES columns), the step cap, and the entry points' arrays
    fresh = numba.njit(parallel=True, **dict(OPTIONS, cache=False))(getattr(batch, lanes).py_func)
    n, w = 3, batch.LANES
    args = (1, 2, False, np.empty((NSTATE, w)), np.empty((NPARAM, w)), np.empty((batch.NTRACK, w)),
            np.empty(w, np.int64), np.empty(w, np.bool_), 10, np.ones((NINIT, n)), np.ones(n, np.int64),
            np.empty((NOUT_FLOAT, n)), np.empty((NOUT_INT, n), np.int64), np.empty((NINIT, n)))
    _assert_no_parfor(fresh, tuple(numba.typeof(a) for a in args))
