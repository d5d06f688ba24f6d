"""``demdt.collide``'s restitution error comes from the metric registry (:mod:`demdt.metrics`): one
path, bit for bit the same as the ``restitution`` metric and as the formula it had before (eq 20)."""

from __future__ import annotations

import numpy as np

from demdt import Material, Pair, collide
from demdt import metrics as M


def test_collide_error_is_the_restitution_metric_bit_for_bit():
    pairs = [Pair.spheres(Material(2500.0, 5e7, 0.3, 0.5, friction=0.3), 0.002),
             Pair.sphere_wall(Material(7800.0, 2.1e11, 0.3, 0.75, friction=0.2), 0.01)]
    for law in ("hertz-mindlin", "linear"):
        res = collide(pair=pairs, velocity=np.array([0.5, 3.0, 10.0])[:, None, None], dt_fraction=np.array(
            [0.01, 0.05, 0.13])[None, :, None], phase=0.37, law=law,
            tangential_velocity=np.array([0.0, 0.0, 1.5])[:, None, None])
        sim = M.outcome_of_results(res)
        metric = M.error("restitution", sim, sim).error_percent
        ok = np.asarray(res.ok)
        assert ok.all()
        assert np.array_equal(res.error_percent, metric)
        assert np.array_equal(res.signed_error_percent, M.signed_restitution_error(res.restitution,
                                                                                  res.target_restitution))
        # the formula batch.py had before it called the registry: the same bits
        e, e0 = np.asarray(res.restitution), np.asarray(res.target_restitution)
        assert np.array_equal(res.error_percent, np.abs(100.0 * (e - e0) / e0))
        assert np.array_equal(res.error_percent, 100.0 * np.abs(e - e0) / e0)
