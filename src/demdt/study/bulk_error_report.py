"""Report of the bulk-error study (:mod:`demdt.study.bulk_error`): HTML, PNG figures, CSV data.

``write_report(study, out_dir)`` writes ``report.html`` (from ``demdt/templates/bulk_error.html.j2``),
``metrics_vs_bulk.png`` (per metric: its error at each rung against the rung's largest bulk |z|, every
case, with the best separating threshold), ``bulk_vs_dt.png`` (per case: the bulk relative difference and
the metrics' errors against dt / t_c), each with the CSV of what it plots, the study's tables as CSV and
``settings.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import metrics as M
from ..verify.ladder import SIGNIFICANCE
from . import bulk_error as B
from .report import _RC, _mpl, _table, save_figure

def _log_ticks(plt, axis, values) -> None:
    """Label a log axis readably: the minor ticks too when the data span less than a decade (else only
    the decades would be labelled, and maybe none)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size and v.max() / v.min() < 10.0:
        axis.set_minor_formatter(plt.matplotlib.ticker.LogFormatterSciNotation(labelOnlyBase=False,
                                                                               minor_thresholds=(2, 0.5)))
    else:
        axis.set_minor_formatter(plt.NullFormatter())


_CASE_STYLE = {"drum": dict(color="C0", marker="o"), "hopper": dict(color="C1", marker="s"),
               "bed": dict(color="C2", marker="^")}
SEVERE_Z = 100.0
"""Where a rung that did not end ok is drawn on the |z| axis (it has no z)."""


def _fig_metrics(plt, study):
    pts = study.rungs[study.rungs.verdict != "reference"].copy()
    pts["plotted_z"] = np.where(pts.verdict == B.SEVERE, SEVERE_Z, pts.max_abs_z.clip(lower=0.05))
    names = list(M.METRICS)
    cols = 4
    fig, axes = plt.subplots(2, cols, figsize=(4.0 * cols, 7.2), squeeze=False)
    sep = study.separation.set_index("metric")
    for ax, m in zip(axes.flat, names):
        for case, g in pts.groupby("case", sort=False):
            st = _CASE_STYLE.get(case, {})
            ok = g.verdict != B.SEVERE
            ax.scatter(g[f"err_{m}"][ok], g.plotted_z[ok], label=case, s=28, **st)
            ax.scatter(g[f"err_{m}"][~ok], g.plotted_z[~ok], s=60, color=st.get("color"), marker="x",
                       label=f"{case}: not ok")
            for _, r in g.iterrows():
                ax.annotate(r.rung, (r[f"err_{m}"], r.plotted_z), fontsize=6.5, xytext=(3, 2),
                            textcoords="offset points")
        ax.axhline(SIGNIFICANCE, color="k", lw=0.8, ls=":")
        thr = sep.loc[m, "threshold_percent"]
        if np.isfinite(thr):
            ax.axvline(thr, color="C3", lw=0.9, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_ticks(plt, ax.xaxis, pts[f"err_{m}"])
        ax.set_title(f"{m}: {int(sep.loc[m, 'misclassified'])} of {int(sep.loc[m, 'of'])} misclassified", fontsize=9.5)
        ax.set_xlabel(f"{m} error at the rung's step (%)")
        ax.set_ylabel("largest bulk |z| (x: not ok)")
    axes.flat[0].legend(fontsize=7)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle(f"binary-collision metric error vs bulk difference to t_c/50 (dotted: {SIGNIFICANCE:g} sigma; "
                 "dashed: the best separating threshold)", fontsize=10)
    fig.tight_layout()
    cols_out = ["case", "rung", "dt_s", "verdict", "max_abs_z"] + [f"err_{m}" for m in names]
    return fig, pts[cols_out]


def _fig_dt(plt, study):
    r = study.rungs[study.rungs.verdict != "reference"]
    cases = list(dict.fromkeys(r.case))
    fig, axes = plt.subplots(1, len(cases), figsize=(5.0 * len(cases), 4.8), squeeze=False)
    shown = ("restitution", "spin", "tangential-restitution", "peak-force")
    for ax, case in zip(axes[0], cases):
        g = r[r.case == case].sort_values("dt_over_tc")
        ok = g.verdict != B.SEVERE
        ax.plot(g.dt_over_tc[ok], g.bulk_difference_percent[ok], "k-o", lw=2, ms=5,
                label="bulk: largest |relative difference| (%)")
        ax.fill_between(g.dt_over_tc[ok], 1e-3, g.noise_floor_percent[ok], color="0.6", alpha=0.3,
                        label=f"its noise: {SIGNIFICANCE:g} sigma (%)")
        for x in g.dt_over_tc[~ok]:
            ax.axvline(x, color="k", lw=1.5, ls="-.", label="bulk run not ok" if x == g.dt_over_tc[~ok].iloc[0] else None)
        pack = g.dt_over_tc / g.dt_over_packing_limit   # the packing limit in units of t_c (NaN: none)
        if np.isfinite(pack).any():
            ax.axvline(float(pack[np.isfinite(pack)].iloc[0]), color="C3", lw=1.2, ls=":",
                       label="packing stability limit (estimate)")
        for i, m in enumerate(shown):
            ax.plot(g.dt_over_tc, g[f"err_{m}"], ls="--", marker=".", color=f"C{i}", label=f"{m} error (%)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_ticks(plt, ax.xaxis, g.dt_over_tc)
        ax.set_ylim(bottom=0.1)
        ax.set_xlabel("dt / t_c (t_c at the top speed)")
        ax.set_title(case, fontsize=10)
    handles = {}
    for ax in axes[0]:                        # one legend for the panels, below them
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=4, fontsize=7.5)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    return fig, r[["case", "rung", "dt_over_tc", "verdict", "bulk_difference_percent", "largest_difference_in",
                  "noise_floor_percent"] + [f"err_{m}" for m in shown]]


def write_report(study, out_dir) -> dict:
    """Write report.html, the figures, their CSVs, every table's CSV and settings.json into ``out_dir``.

    Returns ``{"html": path, "figures": [paths], "csv": [paths], "dir": path}``."""
    from ..templates import render

    plt = _mpl()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs, csvs, sections = [], [], []
    for name, title, make in (("metrics_vs_bulk", "Each metric's error against the bulk difference", _fig_metrics),
                              ("bulk_vs_dt", "Bulk and binary errors against dt", _fig_dt)):
        png, csv, b64 = save_figure(plt, _RC, out, name, lambda: make(plt, study))
        figs.append(png)
        csvs.append(csv)
        sections.append(dict(name=name, title=title, png=b64))
    for tname, df in study.tables().items():
        df.to_csv(out / f"{tname}.csv", index=False)
        csvs.append(str(out / f"{tname}.csv"))
    (out / "settings.json").write_text(json.dumps(dict(settings=study.settings, timings=study.timings), indent=2))
    rung_cols = ["case", "rung", "dt_s", "dt_over_tc", "dt_over_stability", "dt_over_packing_limit", "steps", "wall_time_s", "status", "verdict", "max_abs_z",
                 "bulk_difference_percent", "largest_difference_in", "noise_floor_percent"] + [f"err_{m}" for m in M.METRICS]
    html = render("bulk_error.html.j2", settings=study.settings, timings=study.timings,
                  rungs=_table(study.rungs, rung_cols), separation=_table(study.separation),
                  tracking=_table(study.tracking), figures=sections, table_names=list(study.tables()),
                  significance=SIGNIFICANCE)
    html_path = out / "report.html"
    html_path.write_text(html, encoding="utf-8")
    return {"html": str(html_path), "figures": figs, "csv": csvs, "dir": str(out)}
