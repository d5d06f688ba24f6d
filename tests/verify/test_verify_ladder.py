"""The ladder, the comparison, the verdicts and the outputs of ``demdt verify``, without an engine.

A synthetic case stands in for LIGGGHTS: its observables are white noise (known mean and standard error)
whose mean moves with the time step as the test sets it, and its run status per rung is the test's. The
recommendation is a real :func:`demdt.recommend` (one steel pair, computed once) handed to the ladder.
"""

import json
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy
import pytest

from demdt.advisor import recommend
from demdt.advisor.rules import EDEM_RAYLEIGH_FRACTION, MERCURY_FRACTION
from demdt.errors import DemdtInputError
from demdt.model.contactset import ContactSet
from demdt.model.presets import get_preset
from demdt.verify import ladder as ladder_module
from demdt.verify import impacts as im
from demdt.verify import report
from demdt.verify.case import CaseRun
from demdt.verify.ladder import MAX_PARTICLE_STEPS, RUNG_ROLES, build_ladder, check_cost
from demdt.verify.runner import verify

CONTACTS = ContactSet.of_sizes(get_preset("steel"), [0.004])
SPEEDS = (0.2, 2.0)
N = 400


@pytest.fixture(scope="module")
def rec():
    return recommend(CONTACTS, velocity=SPEEDS)


@pytest.fixture
def patched(rec, monkeypatch):
    calls = []

    def fake(contacts, **kw):
        calls.append((contacts, kw))
        return rec
    monkeypatch.setattr(ladder_module, "recommend", fake)
    return calls


@dataclass(frozen=True)
class Synthetic:
    """mean of "a" = 1 + shift[role]; "b" = 2 always; white noise of sigma 0.1 per sample. ``rec`` is the
    recommendation the (patched) ladder is built from: a run's role is found from its time step."""

    rec: object
    shift: dict = field(default_factory=dict)        # role -> shift of a's mean
    status: dict = field(default_factory=dict)       # role -> run status
    count: dict = field(default_factory=dict)        # role -> particle count
    n_particles: int = 10
    spectrum: bool = False                           # a histogram "impacts" per run

    name: ClassVar[str] = "synthetic"
    description: ClassVar[str] = "white noise"
    observables: ClassVar[dict] = {"a": "the shifted one, J", "b": "the steady one, 1"}

    def contacts(self):
        return CONTACTS

    def speed_range(self):
        return SPEEDS

    def default_time(self, quick):
        return 0.01

    def role(self, time_step):
        rules = {r.name: r.dt_s for r in self.rec.rules}
        dt = self.rec.dt_s
        steps = {"demdt": dt, "2x": 2 * dt, "0.5x": 0.5 * dt, "rayleigh": rules[ladder_module.RAYLEIGH_RULE],
                 "t_c/50": rules[ladder_module.TC50_RULE]}
        return next(role for role, step in steps.items() if step == time_step)

    def run(self, time_step, simulated_time, *, np=1, timeout=60.0):
        k = self.role(time_step)
        rng = numpy.random.default_rng(list(RUNG_ROLES).index(k))
        t = numpy.linspace(0, simulated_time, N)
        series = {"a": 1.0 + self.shift.get(k, 0.0) + 0.1 * rng.standard_normal(N),
                  "b": 2.0 + 0.1 * rng.standard_normal(N)}
        status = self.status.get(k, "ok")
        spectra = {}
        if self.spectrum:
            events = 10.0 ** rng.uniform(-9, -3, 200)
            spectra = {"impacts": im.histogram(im.Impacts(numpy.zeros(200), events, numpy.arange(200) % 2 == 0,
                                                          (0.0, 0.1), 1e-5, 10001), 10.0 ** numpy.arange(-10, 0.1, 0.5))}
        return CaseRun(time_step, status, "" if status == "ok" else "synthetic trouble", self.count.get(k, self.n_particles),
                       time_step * 1e4, t, series, spectra=spectra)


def test_ladder_is_recommend_and_the_rules(rec, patched):
    lad = build_ladder(Synthetic(rec))
    assert patched[0][0] is CONTACTS and patched[0][1]["velocity"] == SPEEDS
    steps = {r.role: r.time_step for r in lad.rungs}
    assert [r.role for r in lad.rungs] == list(RUNG_ROLES)
    assert steps["demdt"] == rec.dt_s and steps["2x"] == 2 * rec.dt_s and steps["0.5x"] == 0.5 * rec.dt_s
    # one pair: the rules are its own Rayleigh time x 0.2 and its shortest contact time (top speed) / 50
    pair = CONTACTS.pairs()[0]
    assert steps["rayleigh"] == pytest.approx(EDEM_RAYLEIGH_FRACTION * pair.rayleigh_time, rel=1e-12)
    assert steps["t_c/50"] == pytest.approx(MERCURY_FRACTION * rec.pairs[0].contact_time_s, rel=0.05)
    assert lad.reference.role == "t_c/50" and all(r.runs for r in lad.rungs)
    quick = build_ladder(Synthetic(rec), quick=True)
    assert quick.reference.role == "0.5x"
    assert [r.role for r in quick.rungs if r.runs] == ["demdt", "2x", "0.5x"]


def test_too_short_a_run_is_refused(rec, patched):
    with pytest.raises(DemdtInputError, match="too short: the run at the largest step") as err:
        build_ladder(Synthetic(rec), simulated_time=999 * 2 * rec.dt_s)
    assert err.value.parameter == "--time"
    build_ladder(Synthetic(rec), simulated_time=1000 * 2 * rec.dt_s)


def test_cost_cap(rec, patched):
    lad = build_ladder(Synthetic(rec), simulated_time=10.0)
    steps = sum(lad.steps(r) for r in lad.rungs)
    assert check_cost(lad, 10) == steps * 10
    n = int(MAX_PARTICLE_STEPS / steps) + 1
    with pytest.raises(DemdtInputError, match="particle-steps") as err:
        check_cost(lad, n)
    assert err.value.parameter == "--time"
    with pytest.raises(DemdtInputError, match="steps"):
        check_cost(build_ladder(Synthetic(rec), simulated_time=1e5), None)


def test_holds_with_the_true_uncertainty(rec, patched):
    res = verify(Synthetic(rec, shift={"2x": 0.2}))
    assert res.status == "holds" and res.exit_code == 0
    mine = {o.name: o for o in res.rung("demdt").observed}
    # white noise: the blocking error is sigma / sqrt(n) within ~25 % (n = 280 samples in the window)
    assert mine["a"].stderr == pytest.approx(0.1 / math.sqrt(280), rel=0.25)
    assert abs(mine["a"].z) < 3
    double = {o.name: o for o in res.rung("2x").observed}
    assert double["a"].z > 8 and double["a"].relative_difference == pytest.approx(0.2, abs=0.03)
    assert double["a"].significant and not double["b"].significant
    ref = {o.name: o for o in res.rung("t_c/50").observed}
    assert math.isnan(ref["a"].z)


@pytest.mark.parametrize("case_kw, status, code", [
    (dict(shift={"demdt": 0.1}), "differs", 1),
    (dict(status={"demdt": "lost-atoms"}), "unstable", 1),
    (dict(status={"t_c/50": "unstable"}), "no-reference", 3),
    (dict(count={"2x": 9}), "inconsistent", 3),
])
def test_verdicts(rec, patched, case_kw, status, code):
    res = verify(Synthetic(rec, **case_kw), jobs=2)
    assert res.status == status and res.exit_code == code, res.message
    assert res.message


def test_quick_runs_three_and_lists_the_rules(rec, patched):
    res = verify(Synthetic(rec), quick=True)
    assert [r.status for r in res.rungs] == ["ok", "ok", "ok", "not-run", "not-run"]
    text = report.format_result(res)
    assert "not-run" in text and "reference: 0.5x" in text


def test_unknown_observable_is_refused_before_running(rec, patched):
    with pytest.raises(DemdtInputError, match="has the observables a, b") as err:
        verify(Synthetic(rec), observables=["c"])
    assert err.value.parameter == "--observable"
    assert not patched      # refused before the recommendation


@pytest.mark.slow
def test_table_json_and_html(rec, patched, tmp_path):
    res = verify(Synthetic(rec, shift={"2x": 0.2}), observables=["a"])
    text = report.format_result(res)
    lines = text.splitlines()
    assert lines[-1].startswith("verdict: holds: ")
    assert any(ln.split()[:1] == ["2x"] and ln.rstrip().endswith("!") for ln in lines)   # the significant one
    assert "b:" not in text      # only the observables asked for
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["status"] == "holds" and d["recommendation"]["dt_s"] == rec.dt_s
    assert [g["role"] for g in d["rungs"]] == list(RUNG_ROLES)
    assert set(d["rungs"][0]["observables"]) == {"a"}
    out = report.write_html(res, tmp_path / "rep")
    assert sorted(p.name for p in out.iterdir()) == ["a.png", "index.html", "verify.json"]
    html = (out / "index.html").read_text()
    assert "Verdict: holds" in html and "data:image/png;base64," in html
    assert json.loads((out / "verify.json").read_text()) == json.loads(json.dumps(d))
    # again into the same directory: files replaced, nothing else left beside it
    report.write_html(res, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


@pytest.mark.slow
def test_html_failure_leaves_nothing(rec, patched, tmp_path, monkeypatch):
    res = verify(Synthetic(rec))
    import demdt.templates

    def broken(*a, **k):
        raise RuntimeError("template exploded")
    monkeypatch.setattr(demdt.templates, "render", broken)
    with pytest.raises(RuntimeError):
        report.write_html(res, tmp_path / "rep")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_spectra_reach_the_table_json_and_html(rec, patched, tmp_path):
    res = verify(Synthetic(rec, spectrum=True), quick=True)
    text = report.format_result(res)
    assert "spectrum impacts" in text and text.count("200 events in 0..0.1 s") == 3
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    ran = [g for g in d["rungs"] if g["status"] == "ok"]
    assert len(ran) == 3 and all(sum(g["spectra"]["impacts"]["counts_ball_ball"]) == 100 for g in ran)
    assert all(g["spectra"] == {} for g in d["rungs"] if g["status"] == "not-run")
    out = report.write_html(res, tmp_path / "rep")
    assert "spectrum_impacts.png" in {p.name for p in out.iterdir()}
    html = (out / "index.html").read_text()
    assert "Spectrum: impacts" in html and html.count("data:image/png;base64,") == 3


def test_a_scalar_without_plateau_is_marked(rec, patched):
    ladder = build_ladder(Synthetic(rec), quick=True)
    run = lambda role, value, plateau: CaseRun(ladder.rungs[0].time_step, "ok", "", 10, 1.0,
                                               scalars={"s": value}, scalar_stderr={"s": 0.1},
                                               scalar_plateau={} if plateau is None else {"s": plateau})
    out = ladder_module.compare({"demdt": run("demdt", 1.5, False), "0.5x": run("0.5x", 1.0, None)}, ladder, ["s"])
    (mine,), (ref,) = out["demdt"], out["0.5x"]
    assert mine.plateau is False and ref.plateau is True
    assert mine.z == pytest.approx(0.5 / math.hypot(0.1, 0.1)) and mine.relative_difference == pytest.approx(0.5)
