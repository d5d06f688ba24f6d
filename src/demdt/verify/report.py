"""The outputs of ``demdt verify``: the text table, and the HTML report with its plots.

:func:`format_result` is the table (the default output; ``--json`` prints
:meth:`demdt.verify.runner.VerifyResult.to_dict` instead). :func:`write_html` writes ``index.html``
(template ``verify.html.j2``), ``verify.json``, one PNG per observable (its block average against dt
with the error bars, the reference band, demdt's recommendation and the rules marked) and one per
spectrum the runs have (the drum's impact energies: a histogram per rung, log energy axis) into a temporary
directory beside the target and moves them there only when everything is written, so a failure leaves
nothing half-written.
"""

from __future__ import annotations

import base64
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import DemdtInputError
from .ladder import RUNG_ROLES, SIGNIFICANCE
from .runner import VERDICTS

_PLOT_ROLES = ("demdt", "rayleigh", "t_c/50")


def _time(t: float) -> str:
    if not math.isfinite(t):
        return "-"
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")):
        if abs(t) >= scale:
            return f"{t / scale:.4g} {unit}"
    return f"{t:.3g} s"


def _num(x: float, digits: int = 4) -> str:
    return "-" if not math.isfinite(x) else f"{x:.{digits}g}"


def savings(result) -> list[tuple[str, float, float]]:
    """(rule, step ratio, wall-clock ratio) of demdt's step against each rule rung that ran: how many times
    fewer steps and less wall-clock time demdt's step takes (NaN where a run is missing)."""
    mine = result.rung("demdt")
    out = []
    for role in ("rayleigh", "t_c/50"):
        r = result.rung(role)
        wall = r.wall_time_s / mine.wall_time_s if r.status != "not-run" and mine.wall_time_s > 0 else math.nan
        out.append((role, r.steps / mine.steps, wall))
    return out


def format_result(result) -> str:
    """The text report: the ladder, one table per observable, the savings and the verdict."""
    rec = result.recommendation
    ref = result.ladder.reference
    v_lo, v_hi = rec.velocity_range_m_s
    lines = [f"demdt verify {result.case}: {result.description}",
             f"  demdt recommends {_time(rec.dt_s)} ({rec.target_error_percent:g} % {rec.metric} error, "
             f"{v_lo:.3g}..{v_hi:.3g} m/s, binding: {rec.binding.pair}, {rec.binding.metric})",
             f"  {result.simulated_time_s:g} s simulated per run; reference: {ref.role} ({_time(ref.time_step)})"
             + ("; --quick: the rules' steps are listed, not run" if result.quick else ""),
             "  mean over the steady window +- its standard error (blocking, Flyvbjerg & Petersen 1989); "
             "diff in combined standard errors",
             "",
             f"  {'rung':<9}{'dt':>11}{'x demdt':>9}  {'status':<11}{'particles':>10}{'steps':>11}{'wall':>10}"]
    for r in result.rungs:
        lines.append(f"  {r.rung.role + ('*' if r.rung.reference else ''):<9}{_time(r.rung.time_step):>11}"
                     f"{r.rung.fraction_of_recommended:>9.3g}  {r.status:<11}"
                     f"{r.n_particles if r.status != 'not-run' else '-':>10}{r.steps:>11}"
                     f"{_num(r.wall_time_s, 3) + ' s' if math.isfinite(r.wall_time_s) else '-':>10}")
    lines.append("  (* the reference)")
    for r in result.rungs:
        if r.status not in ("ok", "not-run"):
            lines.append(f"  {r.rung.role}: {r.message}")
    for name, what in result.observables.items():
        lines += ["", f"  {name}: {what}", f"    {'rung':<9}{'mean':>12}{'+-':>11}{'diff':>9}{'diff %':>9}"]
        for r in result.rungs:
            o = next((o for o in r.observed if o.name == name), None)
            if o is None:
                continue
            mark = "" if o.plateau else " (lower bound: no plateau)"
            z = "ref" if r.rung.reference else (f"{o.z:+.1f}" if math.isfinite(o.z) else "-")
            pct = f"{100 * o.relative_difference:+.1f}" if math.isfinite(o.relative_difference) else "-"
            flag = " !" if o.significant else ""
            lines.append(f"    {r.rung.role:<9}{o.mean:>12.4g}{_num(o.stderr, 2):>11}{z:>9}{pct:>9}{flag}{mark}")
    for name, per in spectra(result).items():
        lines += ["", f"  spectrum {name} (histogram in the HTML report and the JSON):"]
        for role, h in per.items():
            lines.append(f"    {role:<9}{h['impacts']:>7} events in {h['window_s'][0]:.4g}..{h['window_s'][1]:.4g} s, "
                         f"sampled every {_time(h['sample_interval_s'])}"
                         + (f", analysed in {h['analysis_s']:.2g} s" if "analysis_s" in h else ""))
    lines.append("")
    for role, steps, wall in savings(result):
        lines.append(f"  demdt's step against {role}: {steps:.3g} x fewer steps"
                     + (f", {wall:.3g} x less wall-clock time" if math.isfinite(wall) else ""))
    lines += [f"  ! = differs from the reference by more than {SIGNIFICANCE:g} sigma",
              f"  total wall-clock time {result.wall_time_s:.1f} s ({result.jobs} job(s), np {result.np})", "",
              f"verdict: {result.status}: {result.message}"]
    return "\n".join(lines)


def spectra(result) -> dict:
    """{spectrum name: {rung role: histogram}} over the rungs that have one, in ladder order."""
    out = {}
    for r in result.rungs:
        for name, h in r.spectra.items():
            out.setdefault(name, {})[r.rung.role] = h
    return out


# ----------------------------------------------------------------------------- HTML
def _plot_spectrum(plt, per: dict) -> bytes:
    """A step histogram per rung: events per second and per bin against the energy (log axes)."""
    import numpy as np

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    marks = {}
    for k, (role, h) in enumerate(per.items()):
        edges = np.asarray(h["edges_J"])
        counts = sum(np.asarray(v, dtype=float) for key, v in h.items() if key.startswith("counts_"))
        duration = h["window_s"][1] - h["window_s"][0]
        ax.stairs(counts / duration, edges, color=f"C{k}", lw=1.5, label=f"{role} ({h['impacts']} events)")
        marks.update({key: h[key] for key in ("floor_J", "threshold_J") if key in h})
    for (key, value), ls in zip(marks.items(), (":", "--")):
        ax.axvline(value, color="0.4", ls=ls, lw=1, label=key[:-2])
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=10)
    ax.set_xlabel("impact energy (J)")
    ax.set_ylabel("events per second and bin")
    ax.legend(fontsize=7)
    return _png(plt, fig)


def _png(plt, fig) -> bytes:
    """``fig`` laid out, as PNG bytes (100 dpi), and closed."""
    import io

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def _plot(plt, result, name) -> bytes:
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ref = next((o for o in result.rung(result.ladder.reference.role).observed if o.name == name), None)
    if ref is not None and math.isfinite(ref.stderr):
        ax.axhspan(ref.mean - ref.stderr, ref.mean + ref.stderr, color="0.85", label="reference +- 1 s.e.")
    xs, ys, es = [], [], []
    for r in result.rungs:
        o = next((o for o in r.observed if o.name == name), None)
        if o is not None:
            xs.append(r.rung.time_step)
            ys.append(o.mean)
            es.append(o.stderr if math.isfinite(o.stderr) else 0.0)
    ax.errorbar(xs, ys, yerr=es, fmt="o", color="C0", capsize=4, label="block average +- 1 s.e.")
    failed = [r.rung.time_step for r in result.rungs if r.status not in ("ok", "not-run")]
    for k, dt in enumerate(failed):
        ax.axvline(dt, color="C3", ls=":", label="run not ok" if k == 0 else None)
    styles = {"demdt": ("C2", "-"), "rayleigh": ("C1", "--"), "t_c/50": ("C4", "-.")}
    for role in _PLOT_ROLES:
        colour, ls = styles[role]
        ax.axvline(result.rung(role).rung.time_step, color=colour, ls=ls, lw=1, label=RUNG_ROLES[role])
    ax.set_xscale("log")
    ax.set_xlabel("time step dt (s)")
    ax.set_ylabel(name)
    ax.set_title(result.observables[name], fontsize=8)
    ax.legend(fontsize=7)
    return _png(plt, fig)


def check_output_dir(path) -> Path:
    """``path`` as the HTML report's directory: its parent must exist (checked before anything runs)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DemdtInputError("--html", str(path), "exists and is not a directory")
    if not p.resolve().parent.is_dir():
        raise DemdtInputError("--html", str(path), "its parent directory does not exist")
    return p


def write_html(result, directory) -> Path:
    """Write ``index.html``, ``verify.json`` and ``<observable>.png`` into ``directory`` (created; files of
    the same names there are replaced). Everything is written to a temporary sibling first."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from ..templates import render

    target = check_output_dir(directory)
    tmp = Path(tempfile.mkdtemp(prefix=".demdt-verify-", dir=target.resolve().parent))
    try:
        figures = []
        for name in result.observables:
            png = _plot(plt, result, name)
            fname = name.replace("/", "_") + ".png"
            (tmp / fname).write_bytes(png)
            figures.append((name, result.observables[name], fname, base64.b64encode(png).decode("ascii")))
        spectrum_figures = []
        for name, per in spectra(result).items():
            png = _plot_spectrum(plt, per)
            fname = f"spectrum_{name}.png"
            (tmp / fname).write_bytes(png)
            spectrum_figures.append((name, per, fname, base64.b64encode(png).decode("ascii")))
        data = result.to_dict()
        (tmp / "verify.json").write_text(json.dumps(data, indent=2))
        html = render("verify.html.j2", r=data, figures=figures, spectra=spectrum_figures, verdicts=VERDICTS, roles=RUNG_ROLES,
                      savings=savings(result), significance=SIGNIFICANCE)
        (tmp / "index.html").write_text(html)
        if not target.exists():
            os.rename(tmp, target)
        else:
            for f in tmp.iterdir():
                os.replace(f, target / f.name)
            tmp.rmdir()
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return target
