"""`demdt study bulk-error` (issue 10 section 3): the analysis on hand-made rungs, the run cache, the
evaluated steps of recommend, and the quick study for real in LIGGGHTS."""

import json
import math

import numpy as np
import pandas as pd
import pytest

import demdt
from demdt import metrics as M
from demdt.cli import main
from demdt.errors import DemdtInputError
from demdt.study import bulk_error as B
from demdt.verify.case import CaseRun


def _rungs(rows):
    """Rungs with the given (case, verdict, restitution error, spin error, bulk relative difference)."""
    out = []
    for case, verdict, e_rest, e_spin, rel in rows:
        d = dict(case=case, rung="r", verdict=verdict, bulk_difference_percent=100.0 * rel, max_abs_z=1.0)
        for m in M.METRICS:
            d[f"err_{m}"] = np.nan
        d["err_restitution"], d["err_spin"] = e_rest, e_spin
        out.append(d)
    return pd.DataFrame(out)


def test_separation_counts_the_rungs_on_the_wrong_side_of_the_best_threshold():
    # restitution: holds at 1, 4; fails at 5, 20 -> threshold 4, nothing misplaced.
    # spin: holds at 90 and 30, fails at 60 and 2000 -> best threshold misplaces one rung (60 or 90)
    r = _rungs([("a", "holds", 1.0, 90.0, 0.01), ("a", "holds", 4.0, 30.0, 0.02), ("b", "differs", 5.0, 60.0, 0.2),
                ("b", B.SEVERE, 20.0, 2000.0, math.nan), ("a", "reference", 0.1, 1.0, math.nan)])
    sep = B.separation(r).set_index("metric")
    assert sep.loc["restitution", "misclassified"] == 0
    assert sep.loc["restitution", "threshold_percent"] == 4.0
    assert sep.loc["restitution", "of"] == 4          # the reference is not a point
    assert sep.loc["spin", "misclassified"] == 1
    assert sep.loc["spin", "largest_holding_error"] == 90.0 and sep.loc["spin", "smallest_failing_error"] == 60.0
    assert math.isnan(sep.loc["peak-force", "misclassified"])     # no values: not applicable


def test_tracking_is_the_ratio_of_the_bulk_difference_to_the_metric_error():
    r = _rungs([("a", "holds", 2.0, 40.0, 0.01), ("a", "differs", 10.0, 100.0, 0.2), ("a", B.SEVERE, 50.0, 900.0, 9.0)])
    t = B.tracking(r).set_index("metric")
    # bulk 1 % against 2 % and 20 % against 10 %: ratios 0.5 and 2 (the severe rung has no bulk number)
    assert t.loc["restitution", "rungs"] == 2
    assert t.loc["restitution", "median_ratio"] == pytest.approx(1.25)
    assert t.loc["restitution", "min_ratio"] == pytest.approx(0.5) and t.loc["restitution", "max_ratio"] == 2.0
    assert t.loc["spin", "median_ratio"] == pytest.approx((1 / 40 + 20 / 100) / 2)


def test_a_run_survives_the_cache_round_trip(tmp_path):
    run = CaseRun(time_step=1e-6, status="ok", message="", n_particles=60, wall_time_s=3.5,
                  time=np.linspace(0, 1, 5), series={"torque": np.arange(5.0), "ke_rot": np.ones(5)},
                  scalars={"flow": 0.28}, scalar_stderr={"flow": 0.01})
    B.save_run(tmp_path / "r.npz", run)
    back = B.load_run(tmp_path / "r.npz")
    assert back.time_step == run.time_step and back.status == "ok" and back.n_particles == 60
    np.testing.assert_array_equal(back.time, run.time)
    assert list(back.series) == ["torque", "ke_rot"]
    np.testing.assert_array_equal(back.series["torque"], run.series["torque"])
    assert back.scalars == run.scalars and back.scalar_stderr == run.scalar_stderr


def test_evaluated_steps_equal_the_rules_rows_at_the_same_step():
    """recommend(evaluate_steps=[a rule's dt]) gives that rule's every-metric errors exactly: one path."""
    kw = dict(velocity=(0.5, 5.0), impact_angle=(0.0, 60.0), angles=3, speeds=2, phases=8)
    rec = demdt.recommend(**kw)
    rule = rec.rules[0]
    again = demdt.recommend(**kw, evaluate_steps=[rule.dt_s, 2 * rec.dt_s])
    first = again.evaluated_steps[0]
    assert first.dt_s == rule.dt_s
    assert first.metric_errors_percent == rule.metric_errors_percent
    assert first.predicted_error_percent == rule.predicted_error_percent
    assert again.evaluated_steps[1].ratio_to_recommended == pytest.approx(2.0)
    # and the recommendation itself is unchanged by asking
    assert again.dt_s == rec.dt_s


@pytest.mark.parametrize("bad", [-1e-6, 0.0, math.nan, "x"])
def test_bad_evaluated_steps_are_refused_by_name(bad):
    with pytest.raises(DemdtInputError, match="evaluate_steps"):
        demdt.recommend(evaluate_steps=[bad])


def test_study_flags_are_refused_where_they_do_not_apply(capsys, tmp_path):
    assert main(["study", "paper", "--jobs", "2", "--out", str(tmp_path / "x")]) == 2
    assert "--jobs" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()          # refused before anything is written
    assert main(["study", "bulk-error", "--jobs", "0", "--out", str(tmp_path / "y")]) == 2
    assert "--jobs" in capsys.readouterr().err


@pytest.mark.slow
def test_quick_study_in_liggghts(liggghts_available, tmp_path, capsys):
    """The packed bed at demdt's plain step (above its packing stability limit, docs/packing.md) differs from
    t_c/50 and at half of it holds; every metric's error is larger at the larger step; the files are there."""
    assert main(["study", "bulk-error", "--quick", "--json", "--out", str(tmp_path / "out"),
                 "--cache", str(tmp_path / "cache")]) == 0
    out = json.loads(capsys.readouterr().out)
    rungs = {r["rung"]: r for r in out["rungs"]}
    assert rungs["1x"]["verdict"] == "differs" and rungs["1x"]["max_abs_z"] > 3
    assert rungs["0.5x"]["verdict"] == "holds"
    assert rungs["t_c/50"]["verdict"] == "reference"
    for m in ("restitution", "spin", "peak-force"):
        assert rungs["1x"][f"err_{m}"] > rungs["0.5x"][f"err_{m}"] > rungs["t_c/50"][f"err_{m}"]
    # restitution at demdt's step is the 5 % it was chosen for
    assert rungs["1x"]["err_restitution"] == pytest.approx(5.0, abs=0.05)
    files = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"report.html", "metrics_vs_bulk.png", "bulk_vs_dt.png", "rungs.csv", "separation.csv"} <= files
    assert len(list((tmp_path / "cache").glob("bed-*.npz"))) == 3
    # a second run reads the cache and gives the same rungs
    assert main(["study", "bulk-error", "--quick", "--json", "--out", str(tmp_path / "out2"),
                 "--cache", str(tmp_path / "cache")]) == 0
    again = json.loads(capsys.readouterr().out)
    assert [r["max_abs_z"] for r in again["rungs"]] == [r["max_abs_z"] for r in out["rungs"]]


def test_a_refused_cache_leaves_no_output_directory_behind(capsys, tmp_path):
    out = tmp_path / "new" / "out"
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["study", "bulk-error", "--quick", "--out", str(out), "--cache", str(blocker / "x")]) == 2
    err = capsys.readouterr().err
    assert "--cache" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "new").exists()        # the --out it made first is removed again
