"""Report of Chung & Ooi's suite (:mod:`demdt.study.chung_ooi`): one HTML file, PNG figures, CSV data.

``write_report(study, out_dir)`` writes

* ``report.html``: the tests' parameters and sources, the dt -> 0 comparison with the closed forms,
  every figure (base64 PNG) and recommend's steps, from ``demdt/templates/chung_ooi.html.j2``;
* per test ``testN_reference.png`` (oblique tests and test 3: the dt -> 0 curves beside the closed
  forms), ``testN_force.png`` (tests 1, 2: force against overlap and time) and ``testN_error_vs_dt.png`` (the test's error against dt for every integrator, with
  recommend's step marked), each with a CSV of exactly what it plots;
* ``<table>.csv`` for every table of :class:`~demdt.study.chung_ooi.ChungOoiStudy` and
  ``materials.csv``; ``settings.json`` with the settings and timings.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import chung_ooi as CO
from .report import _mpl, _RC, _table, save_figure

# the shared style, lighter: major grid only, fixed margins instead of tight_layout (each halves the drawing time)
_RC_LIGHT = {**_RC, "axes.grid.which": "major", "figure.dpi": 90, "savefig.dpi": 90}
_INTEG_STYLE = {"forward-euler": dict(color="C0", marker="o", ms=3.5),
                "symplectic-euler": dict(color="C2", marker="x", ms=5, ls="none"),
                "velocity-verlet": dict(color="C1", marker="s", ms=3)}
_MODEL_STYLE = {"engine": dict(ls="-", marker="o", ms=4, lw=1.4),
                "rigid-consistent": dict(ls="none", marker="D", ms=5, mfc="none")}


def _fig_reference(plt, study, test):
    """dt -> 0 quantities against the test's abscissa, both models, with the closed form."""
    ref = study.reference[study.reference.test == test.number]
    fig, axes = plt.subplots(1, len(test.quantities), figsize=(5.2 * len(test.quantities), 4.4), squeeze=False)
    for ax, q in zip(axes[0], test.quantities):
        sub = ref[ref.quantity == q]
        for i, (mat, g) in enumerate(sub.groupby("material", sort=False)):
            for model, st in _MODEL_STYLE.items():
                gm = g[(g.model == model) & np.isfinite(g.dt0)].sort_values("x")
                if len(gm):
                    ax.plot(gm.x, gm.dt0, color=f"C{i}", label=f"{mat}, dt -> 0 ({model})", **st)
            gc = g[(g.model == "engine") & g.applies].sort_values("x")
            if len(gc):
                ax.plot(gc.x, gc.closed_form, color="k", ls="--", lw=1.0, marker="+", ms=7,
                        label="closed form" if i == 0 else None)
        ax.set_xlabel(sub.x_name.iloc[0] if len(sub) else "")
        ax.set_title(q, fontsize=10)
        ax.legend(fontsize=7.5)
    fig.suptitle(f"Test {test.number}: {test.title}", fontsize=10.5)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.85, wspace=0.25)
    return fig, ref[["test", "model", "material", "x_name", "x", "sweep_value", "quantity", "dt0", "closed_form",
                     "applies", "consistent", "deviation"]]


def _fig_force(plt, study, test):
    """Chung & Ooi's figures of tests 1, 2: force against overlap and against time, the fine trace
    and the trace at recommend's step, with the Hertz closed form F = F_max (delta/delta_max)^(3/2)."""
    tr = study.traces[study.traces.test == test.number]
    ref = study.reference[(study.reference.test == test.number) & (study.reference.model == "engine")]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for i, (mat, g) in enumerate(tr.groupby("material", sort=False)):
        cf = ref[ref.material == mat].set_index("quantity").closed_form
        for run, st in zip(g.run.unique(), (dict(ls="-", lw=1.6), dict(ls="none", marker="o", ms=4, mfc="none"))):
            gr = g[g.run == run]
            ax1.plot(gr.overlap_m * 1e6, gr.force_n / 1e3, color=f"C{i}", label=f"{mat}, {run}", **st)
            ax2.plot(gr.time_s * 1e6, gr.force_n / 1e3, color=f"C{i}", label=f"{mat}, {run}", **st)
        d = np.linspace(0.0, cf["max_overlap_m"], 60)
        ax1.plot(d * 1e6, cf["peak_force_n"] * (d / cf["max_overlap_m"]) ** 1.5 / 1e3, color="k", ls="--", lw=1.0,
                 label="Hertz closed form" if i == 0 else None)
        ax1.plot([cf["max_overlap_m"] * 1e6], [cf["peak_force_n"] / 1e3], marker="*", ms=11, color="k", ls="none")
        ax2.axvline(cf["contact_duration_s"] * 1e6, color=f"C{i}", ls=":", lw=1.0)
    ax1.set_xlabel("overlap (um)")
    ax1.set_ylabel("normal force (kN)")
    ax2.set_xlabel("time since touch (us); dotted: Hertz t_c")
    ax2.set_ylabel("normal force (kN)")
    ax1.legend(fontsize=7.5)
    fig.suptitle(f"Test {test.number}: {test.title} (velocity Verlet)", fontsize=10.5)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.88, wspace=0.22)
    return fig, tr


def _fig_error(plt, study, test):
    """The test's error (worst over cases, phases and quantities) against dt / t_c, every integrator."""
    sw = study.sweep[(study.sweep.test == test.number) & (study.sweep.quantity == "error")]
    rec = study.recommended[study.recommended.test == test.number]
    fig, ax = plt.subplots(figsize=(8, 5.4))
    for integ, st in _INTEG_STYLE.items():
        g = sw[sw.integrator == integ].sort_values("dt_over_tc")
        y = g.error.where(np.isfinite(g.error) & (g.error > 0))
        ax.plot(g.dt_over_tc, y, label=integ, lw=1.3, **{"ls": "-", **st})
        r = rec[rec.integrator == integ]
        if len(r) and r.status.iloc[0] == "ok":
            ax.axvline(r.dt_over_tc.iloc[0], color=st["color"], ls=":", lw=1.2)
            ax.plot([r.dt_over_tc.iloc[0]], [r.error_at_recommended.iloc[0]], marker="*", ms=13, color=st["color"],
                    mec="k", ls="none", label=f"recommend ({integ}): dt/t_c = {r.dt_over_tc.iloc[0]:.3g}")
    ax.axhline(CO.TARGET_ERROR, color="0.4", lw=0.8, ls=(0, (1, 3)))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("dt / t_c  (t_c: shortest elastic Hertz contact time of the test)")
    ax.set_ylabel("test error (worst case, phase and quantity)")
    ax.set_title(f"Test {test.number}: error against dt ({', '.join(test.quantities)})", fontsize=10)
    if len(sw) and np.nanmax(sw.error) == 0.0:
        ax.text(0.5, 0.5, "error 0 at every dt (no tangential force)", transform=ax.transAxes, ha="center")
    ax.legend(fontsize=8)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.12, top=0.93)
    data = study.sweep[study.sweep.test == test.number]
    marks = rec[["test", "integrator", "status", "dt_s", "dt_over_tc", "error_at_recommended"]].assign(
        quantity="recommended")
    return fig, pd.concat([data, marks.rename(columns={"error_at_recommended": "error"})], ignore_index=True)


def _figures(study):
    for n in study.settings["tests"]:
        test = CO.TESTS[n]
        if test.sweep == "material":
            yield f"test{n}_force", f"Test {n}: force against overlap and time", _fig_force, test
        if test.oblique or test.number == 3:
            yield f"test{n}_reference", f"Test {n}: dt -> 0 against the closed form", _fig_reference, test
        yield f"test{n}_error_vs_dt", f"Test {n}: error against dt, every integrator", _fig_error, test


def summary_table(study) -> pd.DataFrame:
    """Per test: the asserted comparison's worst deviation and verdict, the cases dropped, and
    velocity Verlet's recommended dt / t_c with the test's error there."""
    rows = []
    for n in study.settings["tests"]:
        test = CO.TESTS[n]
        model, tol, why = CO.TOLERANCES[n]
        r = study.reference[(study.reference.test == n) & study.reference.asserted]
        st = study.status[study.status.test == n].iloc[0]
        rec = study.recommended[(study.recommended.test == n) & (study.recommended.integrator == "velocity-verlet")]
        rows.append(dict(test=n, title=test.title, model=model, rows_asserted=len(r),
                         worst_deviation=float(r.deviation.max()) if len(r) else math.nan, tolerance=tol,
                         verdict="agrees" if len(r) and bool(r.within.all()) else ("differs" if len(r) else "-"),
                         cases=int(st.cases), dropped=st.dropped,
                         vv_recommended_dt_over_tc=float(rec.dt_over_tc.iloc[0]) if len(rec) else math.nan,
                         vv_error_at_recommended=float(rec.error_at_recommended.iloc[0]) if len(rec) else math.nan))
    return pd.DataFrame(rows)


def _deviations(ref: pd.DataFrame) -> pd.DataFrame:
    """Worst deviation from the closed form per test, model and quantity (rows where one applies)."""
    r = ref[ref.applies & ref.consistent]
    g = r.groupby(["test", "model", "quantity"], sort=False)
    return g.agg(cases=("deviation", "size"), worst_deviation=("deviation", "max"),
                 tolerance=("tolerance", "max"), asserted=("asserted", "any")).reset_index()


def write_report(study, out_dir) -> dict:
    """Write report.html, the figures, their CSVs, every table's CSV and settings.json into ``out_dir``.

    Returns ``{"html": path, "figures": [paths], "csv": [paths], "dir": path}``.
    """
    from ..templates import render

    plt = _mpl()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs, csvs, sections = [], [], []
    for name, title, make, test in _figures(study):
        png, csv, b64 = save_figure(plt, _RC_LIGHT, out, name, lambda: make(plt, study, test))
        figs.append(png)
        csvs.append(csv)
        sections.append(dict(test=test.number, name=name, title=title, png=b64))
    tables = dict(study.tables(), materials=CO.materials_table(), summary=summary_table(study))
    for tname, df in tables.items():
        df.to_csv(out / f"{tname}.csv", index=False)
        csvs.append(str(out / f"{tname}.csv"))
    (out / "settings.json").write_text(json.dumps(dict(settings=study.settings, timings=study.timings), indent=2,
                                                  default=str))
    ref = study.reference
    html = render("chung_ooi.html.j2", settings=study.settings, timings=study.timings,
                  summary=_table(tables["summary"]), tests=_table(study.tests.drop(columns=["quantities"])),
                  materials=_table(tables["materials"]), figures=sections,
                  recommended=_table(study.recommended.drop(columns=["message"])) if len(study.recommended) else None,
                  deviations=_table(_deviations(ref)),
                  table_names=list(tables))
    html_path = out / "report.html"
    html_path.write_text(html, encoding="utf-8")
    return {"html": str(html_path), "figures": figs, "csv": csvs, "dir": str(out)}
