"""``demdt study NAME [--out DIR] [--quick] [--json]``: run a study and write its report.

Studies (:data:`STUDIES`): ``paper`` (Ghasemi, Mousavi & Banisi 2014, :mod:`demdt.study.ghasemi`),
``chung-ooi`` (Chung & Ooi 2011's benchmark suite, :mod:`demdt.study.chung_ooi`) and ``bulk-error``
(which binary-collision metric predicts the bulk error of the ``demdt verify`` cases in LIGGGHTS,
:mod:`demdt.study.bulk_error`; ``--jobs`` runs at a time, ``--cache DIR`` keeps the runs).
:mod:`demdt.cli` imports this module to build its parser, so nothing heavy is imported here
until :func:`run` is called.
"""

from __future__ import annotations

import json
import sys
import time

STUDIES = {
    # name: (study module, its function, report module, default output directory)
    "paper": (".ghasemi", "paper", ".report", "demdt-paper-study"),
    "chung-ooi": (".chung_ooi", "suite", ".chung_ooi_report", "demdt-chung-ooi-study"),
    "bulk-error": (".bulk_error", "study", ".bulk_error_report", "demdt-bulk-error-study"),
}
RUNS_ENGINE = ("bulk-error",)
"""The studies that run LIGGGHTS and so take ``--jobs`` and ``--cache``."""


def configure_parser(p) -> None:
    """Add the study's arguments to the ``study`` subparser."""
    p.description = ("'paper': reproduce the study of Ghasemi, Mousavi & Banisi (2014): alpha against dt/T for the "
                     "linear and Hertz-Mindlin laws (figs 3, 4), fitted relations like eqs 22/23, dt for 5 % error "
                     "against radius and speed (figs 5-7), the Young's modulus study and a table of every claim of "
                     "the abstract and conclusions, for forward Euler (the paper), velocity Verlet and symplectic "
                     "Euler. 'chung-ooi': Chung & Ooi's (2011) eight benchmark impacts at dt -> 0 against their closed "
                     "forms, then each test's error against dt for every integrator with demdt's recommended step. "
                     "'bulk-error': the verify cases (drum, hopper, bed) run in LIGGGHTS at a ladder of steps, "
                     "against every binary-collision metric's error at those steps (10-20 min on 2 cores). "
                     "Writes report.html (self-contained), PNG figures and CSV data.")
    p.add_argument("name", choices=list(STUDIES), help="the study to run: " + ", ".join(STUDIES))
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output directory (created if missing; default ./demdt-NAME-study)")
    p.add_argument("--quick", action="store_true", help="coarse grids or the shortest runs (seconds; for tests and a first look)")
    p.add_argument("--json", action="store_true", help="print a JSON summary (claims, files, timings) on stdout")
    p.add_argument("--jobs", default="1", metavar="N",
                   help="bulk-error only: LIGGGHTS runs at a time (default 1)")
    p.add_argument("--cache", default=None, metavar="DIR",
                   help="bulk-error only: keep each LIGGGHTS run in DIR and reuse it when the case and step match")


def run(args) -> int:
    """Run the study named by ``args.name``, write the report into ``args.out``; 0 on success."""
    import importlib
    from pathlib import Path

    from ..errors import DemdtInputError, check_choice
    from ..model.options import parse_count

    check_choice("study", args.name, STUDIES)
    study_module, study_function, report_module, default_out = STUDIES[args.name]
    out_arg = default_out if args.out is None else args.out
    out_dir = Path(out_arg)
    extra = {}
    if args.name in RUNS_ENGINE:
        extra = dict(jobs=parse_count(args.jobs, "--jobs", 1, 64), cache_dir=args.cache,
                     progress=None if args.json else (lambda text: print(text, flush=True)))
    elif args.jobs != "1" or args.cache is not None:
        raise DemdtInputError("--jobs" if args.jobs != "1" else "--cache", args.jobs if args.jobs != "1" else args.cache,
                              f"only the studies that run LIGGGHTS take it: {', '.join(RUNS_ENGINE)}")
    created = []        # directories made here, removed again if a later one is refused
    for flag, where in (("--out", out_arg), ("--cache", args.cache)):
        if where is None:
            continue
        try:  # fail before the study runs, not after
            path = Path(where)
            missing = [q for q in (path, *path.parents) if not q.exists()]
            path.mkdir(parents=True, exist_ok=True)
            created += reversed(missing)
            probe = path / ".demdt-write-test"
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            for q in reversed(created):
                q.rmdir()
            raise DemdtInputError(flag, str(where), f"cannot write there ({exc.strerror or exc})") from None
    t0 = time.perf_counter()
    study = getattr(importlib.import_module(study_module, __package__), study_function)(quick=bool(args.quick),
                                                                                        **extra)
    files = importlib.import_module(report_module, __package__).write_report(study, out_arg)
    elapsed = time.perf_counter() - t0
    summary = _SUMMARIES[args.name]
    if args.json:
        out = dict(study=args.name, quick=bool(args.quick), out_dir=files["dir"], html=files["html"],
                   figures=files["figures"], csv=files["csv"], timings=dict(study.timings, total_with_report_s=elapsed),
                   **summary(study, None))
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    summary(study, args)
    print(f"report: {files['html']}  ({len(files['figures'])} figures, {len(files['csv'])} CSV files; "
          f"{elapsed:.1f} s)")
    return 0


def _paper_summary(study, args) -> dict:
    """The claims (JSON when ``args`` is None, else printed)."""
    c = study.claims
    if args is None:
        claims = c[["id", "claim", "unit", "paper_value", "paper_formula", "fe_sim", "vv_sim", "vv_worst_sim",
                    "fe_sim_liggghts", "verdict_formula", "verdict_fe", "verdict_vv", "reason"]]
        return dict(claims=json.loads(claims.to_json(orient="records")))
    w = max(len(s) for s in c.claim)
    print(f"demdt study paper{' (quick)' if args.quick else ''}: {len(c)} claims, "
          f"{int((c.verdict_fe == 'reproduced').sum())} reproduced by forward Euler (the paper's integrator)")
    print(f"{'claim':<{w}}  {'paper':>8}  {'formula':>8}  {'fwd Euler':>9}  {'v.Verlet':>9}  verdict (fwd Euler)")
    for _, r in c.iterrows():
        print(f"{r.claim:<{w}}  {_num(r.paper_value):>8}  {_num(r.paper_formula):>8}  {_num(r.fe_sim):>9}  "
              f"{_num(r.vv_sim):>9}  {r.verdict_fe}")
    return {}


def _chung_ooi_summary(study, args) -> dict:
    """Per test: the dt -> 0 verdict and velocity Verlet's recommended step with the test's error there."""
    from .chung_ooi_report import summary_table

    s = summary_table(study)
    if args is None:
        return dict(tests=json.loads(s.to_json(orient="records")))
    print(f"demdt study chung-ooi{' (quick)' if args.quick else ''}: {len(s)} tests, "
          f"{int((s.verdict == 'agrees').sum())} agree with their closed form at dt -> 0")
    print(f"{'test':>4}  {'dt -> 0 vs closed form':<28}  {'v.Verlet dt/t_c':>15}  {'error there':>11}  title")
    for _, r in s.iterrows():
        verdict = f"{r.verdict} ({_num(r.worst_deviation)} <= {_num(r.tolerance)})" if r.verdict == "agrees" else \
            f"{r.verdict} ({_num(r.worst_deviation)})"
        print(f"{r.test:>4}  {verdict:<28}  {_num(r.vv_recommended_dt_over_tc):>15}  "
              f"{_num(r.vv_error_at_recommended):>11}  {r.title}")
    return {}


def _bulk_error_summary(study, args) -> dict:
    """Per metric: how many rungs its best threshold misplaces, and the bulk/metric error ratio."""
    sep = study.separation.merge(study.tracking, on="metric")
    if args is None:
        return dict(rungs=json.loads(study.rungs.to_json(orient="records")),
                    metrics=json.loads(sep.to_json(orient="records")))
    n = int((study.rungs.verdict != "reference").sum())
    print(f"demdt study bulk-error{' (quick)' if args.quick else ''}: {n} rungs of "
          f"{', '.join(dict.fromkeys(study.rungs.case))} against t_c/50")
    print(f"{'metric':<24}  {'misclassified':>13}  {'threshold %':>11}  {'bulk/metric':>11}")
    for _, r in sep.iterrows():
        print(f"{r.metric:<24}  {_num(r.misclassified):>13}  {_num(r.threshold_percent):>11}  {_num(r.median_ratio):>11}")
    return {}


_SUMMARIES = {"paper": _paper_summary, "chung-ooi": _chung_ooi_summary, "bulk-error": _bulk_error_summary}


def _num(x) -> str:
    return f"{x:.4g}" if x == x else "-"
