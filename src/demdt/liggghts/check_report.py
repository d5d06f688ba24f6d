"""The text report of ``demdt check`` (:func:`format_check`)."""

from __future__ import annotations

import math

from ..cli.format import format_angles, format_speeds
from .check import LIGGGHTS_HERTZ_FACTOR, ScriptCheck, _fmt, _len, _pct

HEADLINES = {"ok": "OK", "marginal": "MARGINAL", "too-large": "TIME STEP TOO LARGE", "unreachable": "NO SAFE STEP",
             "incomplete": "INCOMPLETE", "unreliable": "UNRELIABLE"}
LAW_NAMES = {"hertz-mindlin": "Hertz-Mindlin (model hertz)", "linear": "linear (model hooke)",
             "hertz/stiffness": "model hertz/stiffness (not checked)"}
SHORT_LAW = {"hertz-mindlin": "hertz", "linear": "hooke"}


def format_check(r: ScriptCheck) -> str:
    """The human-readable report printed by ``demdt check``."""
    lines = [
        f"demdt check {r.script}",
        f"  {_law_line(r)}",
        f"  {format_speeds(r.velocity_range_m_s)} ({r.velocity_note}); "
        f"{format_angles(r.impact_angles_deg)}; target {r.target_error_percent:g} % ({_metric_text(r.metric)}), "
        f"phase {r.phase}",
        f"  {_tangential_line(r)}",
        "",
        f"{HEADLINES[r.status]}: {r.message}",
    ]
    lines += [f"  warning: {w}" for w in r.warnings]
    if r.contacts:
        binding = (f"binding: {r.binding_contact} at {r.binding_speed_m_s:.3g} m/s"
                   + (f", {r.binding_angle_deg:g} deg" if len(r.impact_angles_deg) > 1 else "")
                   + (", integrator stability" if r.binding_metric == "stability" else
                      f", {r.binding_metric}" if "," in r.metric else ""))
        if math.isfinite(r.recommended_dt_s):
            err = _pct(r.recommended_error_percent, r.target_error_percent)
            rec = f"{_fmt(r.recommended_dt_s):>12}   (error {err}, {binding})"
        elif math.isfinite(r.recommended_dt_reachable_s):
            n = sum(c.status == "unreachable" for c in r.contacts)
            rec = (f"{_fmt(r.recommended_dt_reachable_s):>12}   (for the contacts a step can make safe; none for "
                   f"{n} contact{'s' if n > 1 else ''}, see above)")
        else:
            rec = f"{'none':>12}   (no step reaches the target; {binding})"
        lines += ["", f"  script timestep         {_fmt(r.timestep_s):>12}", f"  demdt recommends        {rec}"]
    if len(r.runs) > 1:
        lines += ["", f"  runs ({len(r.runs)}):"]
        lines += [f"    {k + 1:>3}  {run.location:<24} timestep {_fmt(run.timestep_s):>10}  {run.context}"
                  f"{'' if run.integrated else '  (no integrator: no collisions)'}".rstrip()
                  for k, run in enumerate(r.runs)]
    lines += ["", "  particle classes:" + ("" if r.particle_classes else " none known (see the notes)")]
    for k, c in enumerate(r.particle_classes):
        frozen = "  immobile (not integrated)" if k in r.immobile_classes else ""
        note = f"  {c.size_note}" if c.size_note else ""
        lines.append(f"    #{k + 1}  type {c.atom_type}  R = {_len(c.radius)}  rho = {c.density:g} kg/m^3  "
                     f"({c.source_line}){frozen}{note}")
    if r.contacts:
        lines += _contact_table(r)
    if r.liggghts_hertz:
        lines += _liggghts_table(r)
    if r.notes:
        lines += ["", "  notes from reading the script:"]
        lines += [f"    {n}" for n in r.notes]
    return "\n".join(lines)


def _metric_text(metric: str) -> str:
    return "restitution error, eq 20" if metric == "restitution" else f"metrics {metric.replace(',', ', ')}"


TANGENTIAL_NAMES = {"history": "tangential history (Mindlin spring with history, Coulomb cap)",
                    "no_history": "tangential no_history (capped dashpot, no spring: not modelled; mu = 0 in demdt)",
                    "off": "no tangential model (LIGGGHTS' default, no tangential force: head-on equivalent)"}


def _tangential_line(r: ScriptCheck) -> str:
    """The tangential models of the contacts and what each is checked as."""
    used: dict = {}
    for c in r.contacts:
        text = TANGENTIAL_NAMES[c.tangential] + ("" if c.tangential_damping else ", tangential_damping off")
        if c.tangential == "history" and not c.tangential_spring:
            text += (" with mu = 0: head-on equivalent" if not c.friction > 0 else
                     f" with mu = {c.friction:g}, checked head-on only (impact angle 0)")
        used.setdefault(text, None)
    if not used:
        return "tangential: no contact checked"
    return "tangential: " + "; ".join(used)


def _law_text(law: str, no_tension: bool, characteristic_velocity: float | None, kn: tuple = ()) -> str:
    name = LAW_NAMES[law]
    if kn:
        name = f"linear (model hooke/stiffness, kn {'-'.join(f'{k:g}' for k in sorted({kn[0], kn[-1]}))} N/m)"
    return (name + (", limitForce on (no tension)" if no_tension else "")
            + (f", characteristicVelocity {characteristic_velocity:g} m/s" if characteristic_velocity else ""))


def _law_line(r: ScriptCheck) -> str:
    """The laws of the contacts (each named with what it applies to when there are several), and
    the integrator; the pair style's law when no contact was checked."""
    if len(r.laws) == 1 or not r.laws:
        law = r.laws[0] if r.laws else None
        text = (_law_text(law.law, law.no_tension, law.characteristic_velocity_m_s, law.stiffness_n_m) if law else
                _law_text(r.model, r.no_tension, r.characteristic_velocity_m_s))
    else:
        text = "; ".join(f"{_law_text(x.law, x.no_tension, x.characteristic_velocity_m_s, x.stiffness_n_m)} for "
                         f"{', '.join(x.applies_to)}" for x in r.laws)
    return f"{text}; {r.integrator}" if len(r.laws) > 1 else f"{text}, {r.integrator}"


def _contact_table(r: ScriptCheck) -> list:
    speeds = r.contacts[0].speeds_m_s
    head_sp = " ".join(f"{v:>7.3g}" for v in speeds)
    shared = {w.atom_type for k, w in enumerate(r.walls) if any(v.atom_type == w.atom_type for v in r.walls[:k])}
    short = [f"#{c.class_a + 1} + #{c.class_b + 1}" if c.class_b is not None
             else f"#{c.class_a + 1} + wall type {c.wall_type}"
             + (f" ({c.wall_index + 1})" if c.wall_type in shared else "") for c in r.contacts]
    many_runs = len(r.runs) > 1
    many_laws = len({(c.law, c.no_tension, c.stiffness_n_m is None) for c in r.contacts}) > 1
    width = max(12, max(len(x) for x in short))
    oblique = len(r.impact_angles_deg) > 1 or r.impact_angles_deg[0] != 0.0
    over = "worst over phase" + (" and impact angle" if oblique else "") + ("" if r.metric == "restitution"
                                                                           else " and metric")
    lines = ["", f"  error of the script's step (%, {over}) at impact speeds (m/s):",
             (f"    {'contact':<{width}} {head_sp}   {'demdt dt':>10} {'binds':<16} {'dt/T_R':>7} {'dt/T_H':>7} "
              f"{'ovl/R':>7} {'mu':>5}  {'status':<11}" + (f" {'law':<14}" if many_laws else "")
              + ("  runs" if many_runs else "")).rstrip()]
    for c, lab in zip(r.contacts, short):
        errs = " ".join(f"{e:>7.3g}" if math.isfinite(e) else f"{'n/a' if math.isnan(e) else '--':>7}"
                        for e in c.script_error_percent)
        short_law = "hooke/stiff" if c.stiffness_n_m is not None else SHORT_LAW[c.law]
        law = f" {short_law + (' limitForce' if c.no_tension else ''):<14}" if many_laws else ""
        runs = "  " + ",".join(str(k + 1) for k in c.runs) if many_runs else ""
        lines.append((f"    {lab:<{width}} {errs}   {_fmt(c.recommended_dt_s):>10} {_binds(c):<16} "
                      f"{c.fraction_of_rayleigh:>7.3g} {c.fraction_of_hertz:>7.3g} {c.max_overlap_ratio:>7.2g} "
                      f"{c.friction:>5.3g}  {c.status:<11}{law}{runs}").rstrip())
    for k, w in enumerate(r.walls):
        lines.append(f"    wall ({k + 1}): type {w.atom_type} {w.kind} ({w.source_line}), {LAW_NAMES[w.model]}"
                     + (", limitForce on" if w.limit_force else ""))
    lines.append(f"    (T_R: Rayleigh time of the pair; T_H: exact Hertz contact time of the pair at "
                 f"{r.velocity_range_m_s[1]:g} m/s; ovl/R: max overlap / smaller radius there; "
                 "binds: the metric (or the integrator's stability) and impact angle that set demdt's step; "
                 "mu: the pair's friction, felt with tangential history at impact angles > 0; '--': no clean "
                 "rebound)")
    return lines


def _binds(c) -> str:
    """What sets a contact's recommended step: ``stability`` or the metric, with its impact angle."""
    what = {"stability": "stability", "restitution": "e"}.get(c.binding_metric, c.binding_metric)
    return what if c.binding_metric == "stability" else f"{what} {c.binding_angle_deg:g} deg"


def _liggghts_table(r: ScriptCheck) -> list:
    lines = ["", f"  LIGGGHTS fix check/timestep/gran, Hertz time at v_rel = {r.velocity_range_m_s[1]:g} m/s "
                 "(each particle against itself):",
             f"    {'class':<22} {'LIGGGHTS T_H':>13} {'correct T_H':>12} {'dt/T_H LIG':>11} {'dt/T_H':>8} "
             f"{'dt/T_R':>8}"]
    for x in r.liggghts_hertz:
        lines.append(f"    {x.label[:22]:<22} {_fmt(x.liggghts_hertz_time_s):>13} {_fmt(x.correct_hertz_time_s):>12} "
                     f"{x.fraction_of_liggghts_hertz:>11.3g} {x.fraction_of_correct_hertz:>8.3g} "
                     f"{x.fraction_of_rayleigh:>8.3g}")
    lines.append(f"    LIGGGHTS uses the full particle mass where m* = m/2 belongs: its Hertz time is "
                 f"2^0.4 = {LIGGGHTS_HERTZ_FACTOR:.3f} x too long.")
    if r.liggghts_fraction_hertz_limit is not None:
        fh = r.liggghts_fraction_hertz_limit
        lig = max(x.fraction_of_liggghts_hertz for x in r.liggghts_hertz)
        cor = max(x.fraction_of_correct_hertz for x in r.liggghts_hertz)
        lines.append(f"    the script's fraction_h = {fh:g}: LIGGGHTS "
                     f"{'would warn' if r.liggghts_would_warn_hertz else 'would not warn'} (dt/T_H = {lig:.3g}); "
                     f"with the correct Hertz time dt/T_H = {cor:.3g}, "
                     f"{'above' if r.correct_hertz_exceeds_limit else 'below'} the limit")
    return lines
