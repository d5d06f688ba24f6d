"""Report writer for the paper study: one self-contained HTML file, PNG figures, CSV data.

``write_report(study, out_dir)`` writes

* ``report.html`` — methods, the claims table, every figure (embedded as base64 PNG) and tables, rendered by
  Jinja2 from ``demdt/templates/paper_study.html.j2`` (:mod:`demdt.templates`);
* ``figN_*.png`` and, beside each, ``figN_*.csv`` with exactly the data plotted;
* ``<table>.csv`` for every DataFrame of :class:`demdt.study.ghasemi.PaperStudy`;
* ``settings.json`` with the study's settings and timings.

Matplotlib runs on the Agg backend (no display needed).
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..laws import get_law
from . import ghasemi as P

US = 1e6
_SCHEME_STYLE = {  # (integrator, phase) -> matplotlib style
    ("forward-euler", "0"): dict(color="C0", ls="-", marker="o", ms=3.5, lw=2.0),
    ("forward-euler", "worst"): dict(color="C9", ls="--", marker=None, lw=1.2),
    ("velocity-verlet", "0"): dict(color="C1", ls="-", marker="s", ms=3.0, lw=1.4),
    ("velocity-verlet", "worst"): dict(color="C3", ls="--", marker=None, lw=1.6),
    ("symplectic-euler", "0"): dict(color="C2", ls="none", marker="x", ms=4.0, lw=1.0),
    ("symplectic-euler", "worst"): dict(color="C2", ls=":", marker=None, lw=1.0),
}
_NAMES = {"forward-euler": "forward Euler", "velocity-verlet": "velocity Verlet", "symplectic-euler": "symplectic Euler"}


def _scheme_label(integrator, phase):
    base = _NAMES[integrator]
    if integrator == "forward-euler" and phase == "0":
        return "forward Euler, phase 0 (the paper)"
    if integrator == "symplectic-euler":
        base += " (= velocity Verlet)"
    return f"{base}, {'phase 0' if phase == '0' else 'worst phase'}"


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


_RC = {"font.size": 10, "axes.grid": True, "grid.alpha": 0.3, "axes.grid.which": "both", "legend.fontsize": 8.5,
       "figure.dpi": 110, "savefig.dpi": 110}


# ------------------------------------------------------------------------------ figures
def _fig_alpha(plt, study, law, number):
    cur = study.curves[study.curves.law == law]
    fits = study.fits
    is_lin = get_law(law).takes_stiffness    # the linear law: dt / T_R, and t_c = T_R under the Rayleigh rule
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.6), sharey=True)
    titles = {"paper": "C = dt / T_R (eq 12, the paper's normalisation)" if is_lin else
              "C = dt / dT_eq17 (eq 17, the paper's normalisation)",
              "contact": "C = dt / t_c (linear: pi/omega_d; Rayleigh rule K makes t_c = T_R)" if is_lin else
              "C = dt / t_c (exact Hertz duration, 2.9432 delta_max / V)"}
    first_handles = None
    for ax, basis in zip(axes, P.BASES):
        sub = cur[(cur.basis == basis) & (cur.stiffness_rule == P.LINEAR_RULE)]
        for (integ, phase), style in _SCHEME_STYLE.items():
            g = sub[(sub.integrator == integ) & (sub.phase == phase)].sort_values("C")
            y = g.alpha_percent.where(g.alpha_percent > 0)
            lab = _scheme_label(integ, phase)
            if phase == "worst":
                g0 = sub[(sub.integrator == integ) & (sub.phase == "0")].sort_values("C")
                if np.allclose(g0.alpha_percent.values, g.alpha_percent.values, rtol=2e-3):
                    lab += " (= phase 0)"
            ax.plot(g.C, y, label=lab, **style)
        if is_lin and basis == "paper":
            lig = cur[(cur.stiffness_rule == "liggghts")]
            for shade, (vc, g) in zip(("0.55", "0.4", "0.25"), lig.groupby("characteristic_velocity_m_s")):
                g = g.sort_values("C")
                ax.plot(g.C, g.alpha_percent.where(g.alpha_percent > 0), color=shade, ls="-.", lw=1.1,
                        label=f"forward Euler, phase 0, LIGGGHTS K at {vc:g} m/s")
            first_handles = ax.get_legend_handles_labels()
        scheme_handles = ax.get_legend_handles_labels()
        pf = fits[(fits.law == law) & (fits.basis == basis) & fits.source.str.startswith("paper")].iloc[0]
        cc = np.geomspace(*P.C_RANGE, 200)
        yy = pf.a * cc + pf.b
        eq = "eq 22" if is_lin else ("eq 23" if basis == "paper" else "eq 23 rescaled to t_c")
        h1, = ax.plot(cc, np.where(yy > 0, yy, np.nan), color="k", ls="--", lw=1.3,
                      label=f"paper's fit ({eq}): alpha = {pf.a:.2f} C - {-pf.b:.4f}")
        ours = fits[(fits.law == law) & (fits.basis == basis) & (fits.source == "demdt") & fits.primary &
                    (fits.integrator == "forward-euler") & (fits.phase == "0")].iloc[0]
        cf = np.geomspace(ours.C_min, ours.C_max, 100)
        h2, = ax.plot(cf, ours.a * cf + ours.b, color="m", ls=":", lw=2.4,
                      label=f"our fit, forward Euler (alpha <= {ours.fit_max_alpha_percent:g} %): "
                            f"alpha = {ours.a:.1f} C - {-ours.b:.3f}")
        ax.legend([h1, h2], [h1.get_label(), h2.get_label()], loc="lower right", fontsize=8, framealpha=0.9)
        ax.axhline(P.TARGET_PERCENT, color="0.3", lw=0.8, ls=(0, (1, 3)))
        ax.text(P.C_RANGE[0] * 1.1, P.TARGET_PERCENT * 1.12, "5 %", fontsize=8, color="0.3")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(*P.C_RANGE)
        ax.set_ylim(1e-3, 400)
        ax.set_xlabel("contact-time coefficient C = dt / T  (-)")
        ax.set_title(titles[basis], fontsize=9.5)
    axes[0].set_ylabel("simulation error alpha = |e_sim - e| / e  (%)")
    handles, labels = scheme_handles if not is_lin else first_handles
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    name = "linear" if is_lin else "Hertz-Mindlin"
    fig.suptitle(f"Fig {number}: simulation error against the contact-time coefficient, {name} law "
                 f"(steel, R = {P.BASE_RADIUS * 100:g} cm, V = {P.BASE_SPEED:g} m/s; alpha(C) is the same for every R, V)",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0.17 if is_lin else 0.14, 1, 0.96))
    cols = ["law", "basis", "integrator", "phase", "stiffness_rule", "characteristic_velocity_m_s", "C",
            "alpha_percent", "signed_alpha_percent", "binding_phase", "contact_steps", "status", "in_fit_range",
            "fit_linear_percent", "fit_power_percent", "fit_paper_percent"]
    return fig, cur[cols]


def _fig_residuals(plt, study):
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    rows = []
    for ax, law in zip(axes, P.LAWS):
        g = study.curves[(study.curves.law == law) & (study.curves.basis == "paper") &
                         (study.curves.integrator == "forward-euler") & (study.curves.phase == "0") &
                         (study.curves.stiffness_rule == P.LINEAR_RULE) & study.curves.in_fit_range].sort_values("C")
        eq = P.PAPER_LAWS[law].equation
        for col, lab, st in (("fit_linear_percent", "our linear fit a C + b", dict(color="m", marker="o", ms=3.5)),
                             ("fit_power_percent", "our power fit k C^p", dict(color="C2", marker="^", ms=3.5)),
                             ("fit_paper_percent", f"paper's {eq} line", dict(color="k", marker="s", ms=3))):
            ax.plot(g.C, g.alpha_percent - g[col], label=lab, lw=1.0, **st)
            rows.append(pd.DataFrame(dict(law=law, model=col.replace("_percent", ""), C=g.C,
                                          alpha_percent=g.alpha_percent, model_percent=g[col],
                                          residual_percent_points=g.alpha_percent - g[col])))
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("C = dt / T (paper's normalisation)  (-)")
        ax.set_ylabel("residual: simulated alpha - model  (% points)")
        ax.set_title(f"{P.PAPER_LAWS[law].title}: forward Euler, "
                     f"phase 0, alpha <= {P.FIT_MAX_ALPHA:g} %", fontsize=9.5)
        ax.legend()
    fig.suptitle("Fit residuals over the fitted range (the paper's lines are scored against our data)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig, pd.concat(rows, ignore_index=True)


def _ticks(axis, values, fmt="{:g}"):
    """Labelled ticks at ``values`` on a log axis (matplotlib labels only decades by default)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    axis.set_major_locator(FixedLocator(list(values)))
    axis.set_major_formatter(FuncFormatter(lambda x, _pos: fmt.format(x)))
    axis.set_minor_formatter(NullFormatter())


RADIUS_TICKS = (0.03, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)
SPEED_TICKS = (0.5, 1, 2, 3, 5, 10)


def _shade_upscaled(ax):
    ax.axvspan(0.15, 1.08, color="0.92", zorder=0)
    ax.text(0.17, 0.97, "upscaled (0.2-1 m)", transform=ax.get_xaxis_transform(), fontsize=8, va="top", color="0.35")
    ax.text(0.031, 0.97, "real (3-10 cm)", transform=ax.get_xaxis_transform(), fontsize=8, va="top", color="0.35")


def _fig5(plt, study):
    d = study.dt_vs_radius
    lin = d[(d.law == P.FIGURE_LAWS["fig5"]) & (d.velocity_m_s == P.BASE_SPEED)]
    fig, ax = plt.subplots(figsize=(8, 5.6))
    _shade_upscaled(ax)
    g0 = lin[(lin.integrator == "forward-euler") & (lin.phase == "0")].sort_values("radius_m")
    ax.plot(g0.radius_m, g0.paper_formula_dt_s * US, color="k", ls="--", lw=1.5, label="paper eq 22")
    for (integ, phase), style in _SCHEME_STYLE.items():
        g = lin[(lin.integrator == integ) & (lin.phase == phase)].sort_values("radius_m")
        ax.plot(g.radius_m, g.dt_s * US, label=_scheme_label(integ, phase), **style)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particle radius R  (m)")
    ax.set_ylabel("time step for alpha = 5 %  (µs)")
    _ticks(ax.xaxis, RADIUS_TICKS)
    _ticks(ax.yaxis, (0.2, 0.5, 1, 2, 5, 10, 20, 50, 100))
    ax.set_title("Fig 5: linear law, dt for 5 % error against radius\n(Rayleigh-rule stiffness: independent of "
                 "the impact speed; steel, E = 210 GPa)", fontsize=10.5)
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig, lin[P._COLUMNS]


def _fig6(plt, study):
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.8))
    dr = study.dt_vs_radius[study.dt_vs_radius.law == P.FIGURE_LAWS["fig6"]]
    ds = study.dt_vs_speed[study.dt_vs_speed.law == P.FIGURE_LAWS["fig6"]]
    srcs = (("paper eq 23", None, dict(ls=":", lw=1.8, marker=None)),
            ("forward Euler, phase 0 (the paper)", PAPER_KEY, dict(ls="-", lw=1.8, marker="o", ms=3.5)),
            ("velocity Verlet, phase 0", ("velocity-verlet", "0"), dict(ls="--", lw=1.4, marker="s", ms=3)),
            ("velocity Verlet, worst phase", ("velocity-verlet", "worst"), dict(ls="-.", lw=1.2, marker=None)))
    ax = axes[0]
    _shade_upscaled(ax)
    _dt_curves(ax, dr, "velocity_m_s", "radius_m", srcs, colour_offset=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particle radius R  (m)")
    ax.set_ylabel("time step for alpha = 5 %  (µs)")
    _ticks(ax.xaxis, RADIUS_TICKS)
    ax.set_title("(a) against radius; colour = impact speed", fontsize=10)
    ax = axes[1]
    _dt_curves(ax, ds, "radius_m", "velocity_m_s", srcs, colour_offset=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("relative impact speed V  (m/s)")
    ax.set_ylabel("time step for alpha = 5 %  (µs)")
    _ticks(ax.xaxis, SPEED_TICKS)
    ax.set_title("(b) against impact speed; colour = radius", fontsize=10)
    from matplotlib.lines import Line2D

    style_h = [Line2D([], [], color="0.2", **st) for _, _, st in srcs]
    axes[0].legend(style_h + [Line2D([], [], color=f"C{i}", lw=3) for i in range(len(dr.velocity_m_s.unique()))],
                   [s[0] for s in srcs] + [f"V = {v:g} m/s" for v in sorted(dr.velocity_m_s.unique())],
                   loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8.5, frameon=False)
    axes[1].legend(style_h + [Line2D([], [], color=f"C{i + 4}", lw=3) for i in range(len(ds.radius_m.unique()))],
                   [s[0] for s in srcs] + [f"R = {r * 100:g} cm" for r in sorted(ds.radius_m.unique())],
                   loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8.5, frameon=False)
    fig.suptitle("Fig 6: Hertz-Mindlin law, dt for 5 % error against radius and impact speed (steel, E = 210 GPa)",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    data = pd.concat([dr.assign(panel="a: against radius"), ds.assign(panel="b: against speed")], ignore_index=True)
    return fig, data[["panel"] + P._COLUMNS]


PAPER_KEY = ("forward-euler", "0")


def _fig7(plt, study):
    r5 = 0.05 if 0.05 in set(study.ratio.radius_m) else float(study.ratio.radius_m.min())
    d = study.ratio[study.ratio.radius_m == r5]
    fig, ax = plt.subplots(figsize=(9, 7.6))
    ax.axhspan(6, 12, color="0.9", zorder=0, label="paper: 6-12x over 0.5-10 m/s")
    g0 = d[(d.scheme == P.PAPER_SCHEME.label) & (d.linear_stiffness_rule == "rayleigh")].sort_values("velocity_m_s")
    ax.plot(g0.velocity_m_s, g0.ratio_paper_formula, color="k", ls="--", lw=1.5, label="paper eq 23 / eq 22")
    for (integ, phase), style in _SCHEME_STYLE.items():
        g = d[(d.integrator == integ) & (d.phase == phase) & (d.linear_stiffness_rule == "rayleigh")]
        g = g.sort_values("velocity_m_s")
        ax.plot(g.velocity_m_s, g.ratio, label=_scheme_label(integ, phase) + ", Rayleigh-rule K", **style)
    for integ, phase, col in (("forward-euler", "0", "C0"), ("velocity-verlet", "0", "C1")):
        g = d[(d.integrator == integ) & (d.phase == phase) & (d.linear_stiffness_rule != "rayleigh")]
        g = g.sort_values("velocity_m_s")
        ax.plot(g.velocity_m_s, g.ratio, color=col, ls=(0, (5, 2, 1, 2)), lw=1.2, marker="v", ms=3.5,
                label=_scheme_label(integ, phase) + ", LIGGGHTS K at V")
    ax.plot([5.0], [7.2], marker="*", ms=14, color="gold", mec="k", ls="none", label="paper: 7.2x at R = 5 cm, 5 m/s")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(0.5, 40)
    ax.set_xlabel("relative impact speed V  (m/s)")
    ax.set_ylabel("dt(Hertz-Mindlin) / dt(linear) at alpha = 5 %  (-)")
    _ticks(ax.xaxis, SPEED_TICKS)
    _ticks(ax.yaxis, (0.5, 1, 2, 3, 5, 7, 10, 20, 30))
    ax.set_title(f"Fig 7: Hertz-Mindlin over linear time step, R = {r5 * 100:g} cm\n"
                 "(the ratio does not depend on R for either stiffness rule)", fontsize=10.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8, ncol=2, frameon=False)
    fig.tight_layout()
    return fig, d


def _fig_modulus(plt, study):
    m = study.modulus[study.modulus.velocity_m_s == P.BASE_SPEED]
    groups = [("linear", "rayleigh", "linear, Rayleigh-rule K"), ("linear", "liggghts (V_char = V)",
                                                                  "linear, LIGGGHTS K (V_char = V)"),
              ("hertz-mindlin", "hertz", "Hertz-Mindlin")]
    schemes = [P.PAPER_SCHEME, P.VERLET_SCHEME, P.VERLET_WORST]
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    w = 0.2
    for j, s in enumerate(schemes + [None]):
        xs, ys = [], []
        for i, (law, rule, _) in enumerate(groups):
            g = m[(m.law == law) & (m.stiffness_rule == rule) & (m.scheme == (s or P.PAPER_SCHEME).label)]
            if len(g):
                xs.append(i + (j - 1.5) * w)
                ys.append(float(g.ratio_paper_formula.iloc[0] if s is None else g.ratio.iloc[0]))
        lab = "paper's formula (eq 22 / 23)" if s is None else _scheme_label(s.integrator, s.phase)
        bars = ax.bar(xs, ys, w, label=lab, color="0.6" if s is None else _SCHEME_STYLE[(s.integrator, s.phase)]["color"])
        ax.bar_label(bars, fmt="%.0f", fontsize=8)
    for y, t, x in ((316.0, "paper: 316x (linear)", 0.5), (100.0, "paper: 100x (Hertz)", 1.5)):
        ax.axhline(y, color="k", ls="--", lw=0.9)
        ax.text(x, y * 1.08, t, fontsize=8.5, ha="center", bbox=dict(fc="white", ec="none", pad=1))
    ax.set_xticks(range(len(groups)), [g[2] for g in groups])
    ax.set_yscale("log")
    ax.set_ylim(10, 1500)
    ax.set_ylabel("dt(E = 2.1 MPa) / dt(E = 210 GPa) at alpha = 5 %  (-)")
    _ticks(ax.yaxis, (10, 20, 50, 100, 200, 316, 500, 1000))
    ax.set_title(f"Fig 8: Young's modulus 210 GPa -> 2.1 MPa (R = {P.BASE_RADIUS * 100:g} cm, V = {P.BASE_SPEED:g} m/s)",
                 fontsize=10.5)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(axis="x", visible=False)
    fig.tight_layout()
    return fig, m


def _fig_stiffness(plt, study):
    s = study.stiffness_rules
    cats = [("rayleigh", math.nan, "Rayleigh rule\n(t_c = T_R)")] + [
        ("liggghts", v, f"LIGGGHTS rule\nV_char = {v:g} m/s") for v in P.LIGGGHTS_VELOCITIES]
    schemes = [P.PAPER_SCHEME, P.VERLET_SCHEME, P.VERLET_WORST]
    fig, ax = plt.subplots(figsize=(9, 5.2))
    w = 0.26
    for j, sc in enumerate(schemes):
        ys = []
        for rule, v, _ in cats:
            g = s[(s.scheme == sc.label) & (s.stiffness_rule == rule)]
            g = g[g.characteristic_velocity_m_s.isna()] if rule == "rayleigh" else g[g.characteristic_velocity_m_s == v]
            ys.append(float(g.dt_linear_s.iloc[0]) * US)
        bars = ax.bar(np.arange(len(cats)) + (j - 1) * w, ys, w, label=_scheme_label(sc.integrator, sc.phase),
                      color=_SCHEME_STYLE[(sc.integrator, sc.phase)]["color"])
        ax.bar_label(bars, fmt="%.2g", fontsize=8)
    eq22 = float(s.paper_eq22_dt_s.iloc[0]) * US
    ax.axhline(eq22, color="k", ls="--", lw=1.0, label=f"paper eq 22: {eq22:.3g} µs")
    ax.set_xticks(range(len(cats)), [c[2] for c in cats])
    ax.set_yscale("log")
    ax.set_ylabel("linear law: dt for alpha = 5 %  (µs)")
    ax.set_ylim(0.12, 40)
    _ticks(ax.yaxis, (0.2, 0.5, 1, 2, 5, 10, 20))
    ax.set_title(f"Fig 9: linear stiffness rule (the paper states none), R = {P.BASE_RADIUS * 100:g} cm, steel", fontsize=10.5)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(axis="x", visible=False)
    fig.tight_layout()
    return fig, s


FIGURES = (
    ("fig3_linear_alpha", "Fig 3: alpha against C, linear law", lambda plt, s: _fig_alpha(plt, s, "linear", 3)),
    ("fig4_hertz_alpha", "Fig 4: alpha against C, Hertz-Mindlin law",
     lambda plt, s: _fig_alpha(plt, s, "hertz-mindlin", 4)),
    ("fig_fit_residuals", "Fit residuals (eqs 22, 23 and ours)", _fig_residuals),
    ("fig5_linear_dt_vs_radius", "Fig 5: linear law, dt(5 %) against radius", _fig5),
    ("fig6_hertz_dt_vs_radius_speed", "Fig 6: Hertz-Mindlin, dt(5 %) against radius and speed", _fig6),
    ("fig7_ratio_vs_speed", "Fig 7: Hertz-Mindlin / linear time step against speed", _fig7),
    ("fig8_youngs_modulus", "Young's modulus study: 210 GPa against 2.1 MPa", _fig_modulus),
    ("fig9_linear_stiffness_rule", "Linear stiffness rule: Rayleigh against LIGGGHTS", _fig_stiffness),
)


# ------------------------------------------------------------------------------ HTML
_CLAIMS_COLUMNS = ["claim", "where", "unit", "paper_value", "paper_formula", "formula_at_printed_precision", "fe_sim",
                   "vv_sim", "vv_worst_sim", "fe_sim_liggghts", "verdict_formula", "verdict_fe", "verdict_vv", "reason"]
_CLAIMS_LABELS = {"paper_value": "paper (printed)", "paper_formula": "(a) paper's formulas eqs 12/17/18/22/23",
                  "formula_at_printed_precision": "formula at printed precision",
                  "fe_sim": "(b) our forward Euler, phase 0", "vv_sim": "(c) our velocity Verlet, phase 0",
                  "vv_worst_sim": "velocity Verlet, worst phase", "fe_sim_liggghts": "forward Euler, LIGGGHTS K (V_char = V)",
                  "verdict_formula": "verdict (a)", "verdict_fe": "verdict (b)", "verdict_vv": "verdict (c)"}
_FIT_COLUMNS = ["source", "law", "basis", "integrator", "phase", "fit_max_alpha_percent", "n_points", "C_min", "C_max",
                "a", "b", "rms_linear", "max_residual_linear", "k", "p", "rms_power", "better",
                "C_at_target_linear_fit", "C_at_target_power_fit", "C_at_target_simulated",
                "implied_contact_time_factor", "dt_formula_linear", "dt_formula_power"]


def _table(df, columns=None, labels=None):
    """A DataFrame as the ``table`` macro of ``macros.html.j2`` takes it: rows, columns, header labels."""
    columns = list(df.columns) if columns is None else columns
    return {"rows": df[columns].to_dict("records"), "columns": columns, "labels": labels or {}}


def _missed(study):
    """How often the dense check found a smaller dt than ``recommend`` reaching 5 % (the report's note)."""
    d = pd.concat([study.dt_vs_radius, study.dt_vs_speed], ignore_index=True).drop_duplicates(
        subset=["law", "scheme", "radius_m", "velocity_m_s", "stiffness_rule"])
    miss = d[d.recommend_window_missed]
    if not len(miss):
        return {"count": 0, "searches": len(d)}
    rel = (miss.dt_recommend_s / miss.dt_s - 1.0) * 100
    worst = miss.loc[rel.idxmax()]
    return {"count": len(miss), "searches": len(d), "median_percent": float(rel.median()),
            "worst_percent": float(rel.max()), "worst_law": worst.law, "worst_scheme": worst.scheme}


def _html(study, sections):
    """report.html: the template ``paper_study.html.j2`` filled with the study's tables and figures."""
    from ..templates import render

    c = study.claims
    tim = study.timings
    return render("paper_study.html.j2", settings=study.settings, run_time_s=tim.get("total_s", float("nan")),
                  dt_searches=tim.get("dt_searches", 0), n_reproduced=int((c.verdict_fe == "reproduced").sum()),
                  claims=_table(c, _CLAIMS_COLUMNS, _CLAIMS_LABELS),
                  fits=_table(study.fits[study.fits.integrator != "symplectic-euler"], _FIT_COLUMNS),
                  modulus=_table(study.modulus.drop(columns=["integrator", "phase"])),
                  stiffness_rules=_table(study.stiffness_rules.drop(columns=["integrator", "phase"])),
                  ratio=_table(study.ratio[study.ratio.integrator != "symplectic-euler"].drop(
                      columns=["integrator", "phase"])),
                  figures=sections, missed=_missed(study), table_names=study.TABLES)


def _fig_to_png(fig, path):
    fig.savefig(path)
    data = Path(path).read_bytes()
    return base64.b64encode(data).decode("ascii")


def save_figure(plt, rc: dict, out: Path, name: str, make) -> tuple[str, str, str]:
    """Draw ``make()`` -> (figure, DataFrame of what it plots) under the style ``rc``, write
    ``name.png`` and ``name.csv`` into ``out``; return (PNG path, CSV path, the PNG as base64). Every
    study report writes its figures through this."""
    with plt.rc_context(rc):
        fig, data = make()
    png, csv = out / f"{name}.png", out / f"{name}.csv"
    b64 = _fig_to_png(fig, png)
    plt.close(fig)
    data.to_csv(csv, index=False)
    return str(png), str(csv), b64


def write_report(study, out_dir) -> dict:
    """Write report.html, the PNG figures, their CSVs and every table's CSV into ``out_dir``.

    Returns ``{"html": path, "figures": [paths], "csv": [paths], "dir": path}``.
    """
    plt = _mpl()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs, csvs, sections = [], [], []
    for name, title, make in FIGURES:
        png, csv, b64 = save_figure(plt, _RC, out, name, lambda: make(plt, study))
        figs.append(png)
        csvs.append(csv)
        sections.append((name, title, b64))
    for tname, df in study.tables().items():
        p = out / f"{tname}.csv"
        df.to_csv(p, index=False)
        csvs.append(str(p))
    (out / "settings.json").write_text(json.dumps(dict(settings=study.settings, timings=study.timings), indent=2,
                                                  default=str))
    html_path = out / "report.html"
    html_path.write_text(_html(study, sections), encoding="utf-8")
    return {"html": str(html_path), "figures": figs, "csv": csvs, "dir": str(out)}


def _dt_curves(ax, df, group_col, x_col, srcs, colour_offset):
    """One colour per value of ``group_col``, one line style per source (paper formula or a simulation)."""
    for i, val in enumerate(sorted(df[group_col].unique())):
        sel = df[df[group_col] == val]
        for _lab, key, st in srcs:
            if key is None:  # the paper's formula, stored beside the forward-Euler phase-0 rows
                g = sel[(sel.integrator == "forward-euler") & (sel.phase == "0")]
            else:
                g = sel[(sel.integrator == key[0]) & (sel.phase == key[1])]
            g = g.sort_values(x_col)
            y = g.paper_formula_dt_s if key is None else g.dt_s
            ax.plot(g[x_col], y * US, color=f"C{i + colour_offset}", **st)
