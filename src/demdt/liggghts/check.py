"""``demdt check in.liggghts``: is the time step of a LIGGGHTS script accurate enough?

check = the contact set of every run of the script + :func:`demdt.recommend` + the script's
step evaluated. The script is read with :func:`demdt.liggghts.parse_script` (never run), which
executes its control flow and records the state of every ``run`` (a
:class:`~demdt.liggghts.RunState`). :func:`~demdt.liggghts.check_contacts.script_contacts`
builds every contact of every state (class x class like-with-like included, class x active
wall, each contact with its own law options), merges identical ones and takes for each the
largest step of the runs in which it is active. Then per unique contact:

* the error (%) of the script's step: simulated with :func:`demdt.collide` (LIGGGHTS' law,
  ``limitForce``, its tangential model, ``nve/sphere`` = velocity Verlet), worst over the contact
  phase, the impact angles and the metrics asked for, at each impact speed;
* the step demdt recommends (:func:`demdt.recommend` on the same question: the impact-angle axis and
  metrics of :class:`~demdt.model.options.RunOptions`, ``demdt recommend``'s defaults), called once
  per similarity group, with what binds it (a metric or the stability limit) and where;
* the maximum overlap / smaller radius at the top speed (the validity envelope);
* the step as a fraction of the Rayleigh and Hertz times of that contact;

and per particle class LIGGGHTS' own ``fix check/timestep/gran`` Hertz figure next to the
correct one (LIGGGHTS uses the full particle mass where m* = m/2 belongs: its Hertz time is
2^0.4 = 1.32 x too long, see :func:`demdt.engines.liggghts.check_timestep_hertz_time`).

Tangential models (docs/check.md, "Impact angles and friction"): ``tangential history`` with mu > 0
runs demdt's tangential law with LIGGGHTS' rules and the script's mu; no tangential model (LIGGGHTS
3.8's default: no tangential force), ``no_history`` (a capped dashpot demdt does not model; the
normal motion does not feel it) and mu = 0 are evaluated with mu = 0, head-on equivalent.

Similarity: contacts whose collision is the same in dimensionless form (overlap in units of the
elastic scale, time in units of the contact time) have safe steps proportional to t_c(v_max)
(:func:`_similarity_key` says what that form depends on). :func:`demdt.recommend` is therefore
called on the contact of shortest t_c(v_max) of each group, and the safe step of every other
contact of the group is scaled from it (tests check the scaling against direct calls). That is
what makes 20 size classes (230 contacts) answer in under a second.

Default speed range 0.5..10 m/s: the paper's range (Ghasemi, Mousavi & Banisi), from gentle
flow in chutes and hoppers (~0.5-2 m/s) up to the impacts in tumbling mills and free falls of a
few metres (~10 m/s). Speeds the script states above it (``fix check/timestep/gran ... vmax v``
as a relative speed 2v, ``characteristicVelocity``, and every speed the reader reports: insert
velocities, ``set vx``, ``velocity``, moving meshes) raise the top of the range and are named.

Statuses and exit codes (docs/check.md): ok 0; marginal, too-large, unreachable 1; incomplete,
unreliable 3. A step known to be too large outranks 3.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .. import exitcodes
from .. import metrics as M
from ..errors import DemdtInputError, check_real
from ..jsonout import json_safe
from ..laws import get_law, law_takes_stiffness
from ..model.options import DEFAULT_SPEED_RANGE, DEFAULT_TARGET_ERROR, RunOptions
from ..model.validity import (LISTED_CONTACTS, OVERLAP_UNRELIABLE_RATIO, Validity, contact_validity, envelope_speed,
                              overlap_ratio, with_envelope_speed)
from .check_contacts import ScriptContact, script_contacts
from . import ParticleClass, ScriptError, ScriptSetup, parse_script

__all__ = ["check_script", "ScriptCheck", "ContactCheck", "ScriptLaw", "LiggghtsHertzCheck", "format_check",
           "LIGGGHTS_HERTZ_FACTOR", "EXIT_CODES"]

LIGGGHTS_HERTZ_FACTOR = 2.0 ** 0.4   # LIGGGHTS' Hertz time / the correct one (full mass for m* = m/2)
EXIT_CODES = {"ok": exitcodes.OK, "marginal": exitcodes.NEGATIVE, "too-large": exitcodes.NEGATIVE,
              "unreachable": exitcodes.NEGATIVE, "incomplete": exitcodes.UNRELIABLE, "unreliable": exitcodes.UNRELIABLE}
# which verdict wins when several apply: a step known to be too large first, "ok" last
_PRECEDENCE = ("too-large", "unreachable", "incomplete", "unreliable", "marginal", "ok")


@dataclass(frozen=True)
class ContactCheck:
    """One unique contact of the script (two particle classes, or a class and a wall)."""

    label: str
    kind: str                               # "sphere-sphere" | "sphere-wall"
    class_a: int                            # index into ScriptCheck.particle_classes
    class_b: int | None                     # None for a wall
    wall_type: int | None
    wall_index: int | None                  # index into ScriptCheck.walls
    runs: tuple                             # indices into ScriptCheck.runs where it is active
    law: str
    no_tension: bool
    characteristic_velocity_m_s: float | None
    timestep_s: float                       # the largest step of those runs
    restitution: float
    friction: float                         # the pair's Coulomb mu (coefficientFriction; no effect head-on)
    speeds_m_s: tuple
    script_error_percent: tuple             # worst (or mean) over phase, per speed (inf: no clean rebound)
    script_worst_error_percent: float
    script_worst_speed_m_s: float
    script_status: str                      # collide status at the worst case ("ok" or why not)
    recommended_dt_s: float                 # collision error and stability limit; NaN when no step reaches the target
    recommended_error_percent: float
    binding_speed_m_s: float
    rayleigh_time_s: float
    hertz_time_s: float                     # exact elastic Hertz duration of this pair at v_max
    contact_time_s: float                   # contact time of the contact's law at v_max
    fraction_of_rayleigh: float             # timestep_s / rayleigh_time_s
    fraction_of_hertz: float                # timestep_s / hertz_time_s
    max_overlap_ratio: float                # dt -> 0 max overlap / smaller radius at v_max
    envelope_speed_m_s: float               # speed at which that ratio reaches 10 % (NaN when within at v_max)
    status: str                             # ok | marginal | too-large | unreachable
    note: str = ""                          # why it is unreachable, when it is
    stiffness_n_m: float | None = None      # model hooke/stiffness: the kn of this contact (N/m)
    tangential: str = "off"                 # the script's tangential model: off | no_history | history
    tangential_damping: bool = True         # tangential_damping on
    tangential_stiffness_ratio: float | None = None   # linear law: k_t/k_n as LIGGGHTS runs it (hooke: 1)
    tangential_spring: bool = False         # evaluated with the tangential spring (history and mu > 0);
                                            # else head-on-equivalent (mu = 0: no tangential force in the kernel)
    metrics: tuple = ("restitution",)       # the metrics this contact is held to
    script_worst_angle_deg: float = 0.0     # impact angle of the worst error of the script's step
    script_worst_metric: str = "restitution"
    binding_metric: str = "restitution"     # what sets recommended_dt_s: a metric of ``metrics`` or stability
    binding_angle_deg: float = 0.0          # impact angle where recommended_dt_s binds
    stability_limit_s: float = math.nan     # the integrator's limit (tangential-rotational mode included)


@dataclass(frozen=True)
class LiggghtsHertzCheck:
    """``fix check/timestep/gran``'s Hertz time for one particle class, and the correct value."""

    label: str
    class_index: int
    relative_speed_m_s: float
    liggghts_hertz_time_s: float            # what LIGGGHTS computes (full mass for m*)
    correct_hertz_time_s: float             # same collision with m* = m/2
    rayleigh_time_s: float                  # LIGGGHTS' Rayleigh time of the class (correct)
    fraction_of_liggghts_hertz: float       # dt / liggghts_hertz_time_s (the run that gives the largest)
    fraction_of_correct_hertz: float        # dt / correct_hertz_time_s
    fraction_of_rayleigh: float


@dataclass(frozen=True)
class ScriptLaw:
    """One contact law the script uses and the contacts it applies to (the pair style's law need
    not be a wall's: each wall has its own model and limitForce)."""

    law: str                                # "hertz-mindlin" | "linear"
    no_tension: bool                        # limitForce on
    characteristic_velocity_m_s: float | None   # linear law only
    applies_to: tuple                       # "sphere-sphere contacts", "wall type T", in order of first use
    stiffness_n_m: tuple = ()               # model hooke/stiffness: the distinct kn of its contacts (N/m)


@dataclass(frozen=True)
class RunSummary:
    """One executed ``run`` of the script, as the report names it."""

    location: str
    context: str
    timestep_s: float
    integrated: bool = True                 # False: no integrator active, no collision in this run


@dataclass(frozen=True)
class ScriptCheck:
    """Result of :func:`check_script` (SI units). ``exit_code`` per docs/check.md."""

    script: str
    status: str                             # see EXIT_CODES
    message: str
    timestep_s: float                       # the largest step of any run
    recommended_dt_s: float
    recommended_error_percent: float
    recommended_dt_reachable_s: float       # the step for the contacts a step can make safe (= recommended_dt_s
                                            # when every contact is reachable; NaN when none is)
    binding_contact: str
    binding_contact_index: int | None       # index into contacts
    binding_metric: str                     # a metric of ``metric`` | stability | "" (no contact)
    binding_speed_m_s: float
    target_error_percent: float
    velocity_range_m_s: tuple
    velocity_note: str
    model: str                              # the pair style's law (each contact's own: laws, contacts)
    integrator: str
    no_tension: bool                        # the pair style's limitForce
    characteristic_velocity_m_s: float | None   # the pair style's, when it is linear
    laws: tuple                             # ScriptLaw: every law of the contacts checked
    phase: str
    runs: tuple                             # RunSummary
    particle_classes: tuple
    walls: tuple
    contacts: tuple
    liggghts_hertz: tuple
    liggghts_hertz_min_s: float             # LIGGGHTS' figure: min over classes
    correct_hertz_min_s: float
    liggghts_rayleigh_min_s: float
    liggghts_fraction_hertz_limit: float | None     # the script's own fraction_h, if it has the fix
    liggghts_fraction_rayleigh_limit: float | None
    liggghts_would_warn_hertz: bool | None          # with its 2^0.4-too-long Hertz time
    correct_hertz_exceeds_limit: bool | None        # the same test with the correct Hertz time
    max_overlap_ratio: float                # largest over contacts (NaN without contacts)
    validity_status: str                    # ok | warn | unreliable (model.validity); "" without contacts
    reliable_up_to_m_s: float               # unreliable: the speed below which every contact is within the envelope
    validity_message: str                   # the overlap warning ("" when within 1 %); also on stderr in the CLI
    immobile_classes: tuple = ()            # indices of the classes no run integrates (a base layer)
    incomplete: tuple = ()                  # what the check could not account for (status incomplete)
    warnings: tuple = ()                    # shown next to the verdict
    source_files: tuple = ()
    notes: tuple = field(default=())
    metric: str = "restitution"             # the metric set the step is held to (comma-separated)
    impact_angle_range_deg: tuple = (0.0, 0.0)
    impact_angles_deg: tuple = (0.0,)
    binding_angle_deg: float = math.nan     # impact angle of the binding contact's binding case

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.status]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["exit_code"] = self.exit_code
        d["metrics"] = self.metric.split(",")     # as recommend's JSON has it
        d["particle_classes"] = [
            {"atom_type": c.atom_type, "radius_m": c.radius, "density_kg_m3": c.density,
             "source": str(c.source_line)} for c in self.particle_classes]
        d["walls"] = [{"atom_type": w.atom_type, "kind": w.kind, "source": str(w.source_line), "model": w.model,
                       "limit_force": bool(w.limit_force)} for w in self.walls]
        d["source_files"] = [str(p) for p in self.source_files]
        return json_safe(d)


# ---------------------------------------------------------------------------------------
def check_script(path, velocities=None, target_error: float = DEFAULT_TARGET_ERROR, *, variables: dict | None = None,
                 phase="worst", speeds: int = 5, phases: int = 24, radius: float | None = None,
                 density: float | None = None, setup: ScriptSetup | None = None, impact_angle=None,
                 angles: int | None = None, metric=None) -> ScriptCheck:
    """Check the time step of the LIGGGHTS input script at ``path``.

    velocities : None (default range, see the module doc), one speed, or (v_min, v_max) in m/s
        -- relative impact speeds |V| of the colliding bodies (V_n = |V| cos theta at angle theta).
    target_error : admissible error as a fraction (0.05 = 5 %, the paper's alpha, eq 20).
    variables : index variables predefined as with LIGGGHTS' ``-var name value``.
    phase : ``worst`` (default), ``mean`` or a fixed contact phase in [0, 1).
    speeds, phases : grid sizes over the speed range and the contact phase.
    radius, density : m, kg/m^3 -- size and density of the particles the script reads from
        ``read_restart``/``read_data`` or pours without sizes (both needed together).
    setup : an already parsed :class:`ScriptSetup` (then ``path`` only labels the report).
    impact_angle, angles, metric : the impact-angle axis (degrees from the normal, a range or one
        angle; ``velocities`` are then impact speeds |V|), its count and the metric(s) the step is held
        to, as for :func:`demdt.recommend`; None: the defaults of
        :class:`~demdt.model.options.RunOptions` (``demdt recommend``'s: 0-80 degrees, 9 angles,
        restitution).

    Raises :class:`demdt.DemdtInputError` (a :class:`ScriptError` naming file and line for
    script problems).
    """
    question = dict(impact_angle=impact_angle, angles=angles, metric=metric)
    opts = RunOptions(target_error=target_error, velocity=DEFAULT_SPEED_RANGE if velocities is None else velocities,
                      phase=phase, speeds=speeds, phases=phases,
                      **{k: v for k, v in question.items() if v is not None})
    target, phase, n_speeds, n_phases = opts.target_error, opts.phase, opts.speeds, opts.phases
    a_lo, a_hi = opts.impact_angle
    angle_values = np.linspace(a_lo, a_hi, opts.angles) if a_lo != a_hi and opts.angles > 1 else np.array([a_hi])
    phase_values = (np.arange(n_phases) / n_phases) if isinstance(phase, str) else np.array([phase])
    if (radius is None) != (density is None):
        given, missing = ("radius", "density") if density is None else ("density", "radius")
        raise DemdtInputError(given, radius if density is None else density,
                              f"given without {missing}: give both radius (m) and density (kg/m^3) for particles "
                              "of unknown size")
    if setup is None:
        setup = parse_script(path, variables=variables)

    runs = setup.runs
    findings = tuple(setup.findings)
    unknown = [f for f in findings if f.kind == "unknown-particles"]
    user = _user_classes(unknown, radius, density, setup, runs) if radius is not None else ()
    problems: list = []
    contacts, classes, walls = script_contacts(runs, lambda k, r: tuple(r.particle_classes) + user, problems)
    if not classes and not unknown:
        raise ScriptError(setup.path, setup.timestep_source.line if setup.timestep_source else 0,
                          "the script creates no particles (no particle templates, create_atoms or "
                          "'set type T diameter ...'); there is nothing to check")
    incomplete = [f"{f.location}: {f.message}" for f in findings if f.kind == "unsupported"] + problems
    if classes and not contacts and not incomplete:
        incomplete.append("no particle moves during any run (no fix nve/sphere integrates them while a run "
                          "executes): demdt has no collision to check")
    if unknown and radius is None:
        incomplete += [f"{f.location}: {f.message}" for f in unknown]
    warnings = [f"{f.location}: LIGGGHTS 3.8 refuses this script: {f.message}"
                for f in findings if f.kind == "liggghts-refuses"]
    if user:
        warnings.append(f"particles of unknown size checked as R = {_len(radius)}, rho = {density:g} kg/m^3 "
                        "(--radius/--density)")
    elif radius is not None:
        warnings.append("--radius/--density not used: the script gives the size of every particle")

    v_lo, v_hi, v_note = _velocity_range(None if velocities is None else opts.velocity, setup, runs, findings)
    speed_values = np.geomspace(v_lo, v_hi, n_speeds) if n_speeds > 1 and v_hi > v_lo else np.array([v_hi])
    grid = dict(speed_values=speed_values, phase_values=phase_values, phase=phase, target=target,
                v_range=(v_lo, v_hi), n_speeds=n_speeds, n_phases=n_phases, angle_values=angle_values,
                angle_range=opts.impact_angle, metrics=tuple(opts.metric.split(",")))
    labels = [_class_label(k, c) for k, c in enumerate(classes)]
    rows, not_evaluated = _evaluate(contacts, labels, walls, grid)
    incomplete += not_evaluated

    dt_max = max(r.timestep_s for r in runs)
    lig = _liggghts_hertz(runs, classes, labels, user, v_hi)
    tc = setup.timestep_check
    t_l_min = min((x.liggghts_hertz_time_s for x in lig), default=math.nan)
    t_c_min = min((x.correct_hertz_time_s for x in lig), default=math.nan)
    fh = tc.fraction_hertz if tc else None
    fr = tc.fraction_rayleigh if tc else None
    warn_l = max(x.fraction_of_liggghts_hertz for x in lig) > fh if tc and lig else None
    warn_c = max(x.fraction_of_correct_hertz for x in lig) > fh if tc and lig else None

    # ---- verdict --------------------------------------------------------------------------------
    rec_dt, rec_err, b_idx = _overall(rows)
    b = rows[b_idx] if b_idx is not None else None
    validity = _validity(rows, b_idx if math.isfinite(rec_dt) else None, v_lo, v_hi)
    present = {r.status for r in rows}
    if incomplete:
        present.add("incomplete")
    if validity is not None and not validity.reliable:
        present.add("unreliable")
    status = next(s for s in _PRECEDENCE if s in present or s == "ok")
    reach_dt = _reachable_dt(rows)
    envelope_note = _envelope_warning(validity, status, rows, b_idx, v_lo, v_hi) if validity is not None else ""
    if envelope_note and status != "unreliable":
        warnings.append(envelope_note)
    message = _message(status, rows, rec_dt, reach_dt, grid, incomplete, validity)
    return ScriptCheck(
        script=str(setup.path), status=status, message=message, timestep_s=dt_max,
        recommended_dt_s=rec_dt, recommended_error_percent=rec_err, recommended_dt_reachable_s=reach_dt,
        binding_contact=rows[b_idx].label if b_idx is not None else "", binding_contact_index=b_idx,
        binding_metric=b.binding_metric if b else "", binding_speed_m_s=b.binding_speed_m_s if b else math.nan,
        target_error_percent=100.0 * target,
        velocity_range_m_s=(v_lo, v_hi), velocity_note=v_note, model=setup.model, integrator=setup.integrator,
        no_tension=setup.limit_force,
        characteristic_velocity_m_s=setup.characteristic_velocity if law_takes_stiffness(setup.model) else None,
        laws=_laws(rows),
        phase=str(phase), runs=tuple(RunSummary(str(r.location), r.context, r.timestep_s, r.integrated) for r in runs),
        particle_classes=classes, walls=walls, contacts=tuple(rows), liggghts_hertz=tuple(lig),
        liggghts_hertz_min_s=t_l_min, correct_hertz_min_s=t_c_min,
        liggghts_rayleigh_min_s=min((x.rayleigh_time_s for x in lig), default=math.nan),
        liggghts_fraction_hertz_limit=fh, liggghts_fraction_rayleigh_limit=fr,
        liggghts_would_warn_hertz=warn_l, correct_hertz_exceeds_limit=warn_c,
        max_overlap_ratio=validity.max_overlap_ratio if validity is not None else math.nan,
        validity_status=validity.status if validity is not None else "",
        reliable_up_to_m_s=validity.reliable_up_to_m_s if validity is not None else math.nan,
        validity_message=envelope_note,
        immobile_classes=tuple(k for k, c in enumerate(classes)
                               if not any(c in r.particle_classes and r.moves(c) for r in runs)),
        incomplete=tuple(incomplete), warnings=tuple(warnings), source_files=tuple(setup.source_files),
        notes=tuple(setup.notes), metric=opts.metric, impact_angle_range_deg=tuple(opts.impact_angle),
        impact_angles_deg=tuple(float(a) for a in angle_values),
        binding_angle_deg=b.binding_angle_deg if b else math.nan)


def _user_classes(unknown, radius, density, setup, runs) -> tuple:
    """Particle classes for the particles of unknown size, from --radius/--density."""
    r = check_real("radius", radius, low=0.0)
    rho = check_real("density", density, low=0.0)
    types = [f.atom_type for f in unknown if f.atom_type is not None]
    if not types and unknown:
        wall_types = {w.atom_type for run in runs for w in run.walls}
        n = setup.n_atom_types or 1
        types = [t for t in range(1, n + 1) if t not in wall_types] or list(range(1, n + 1))
    out = []
    for t in dict.fromkeys(types):
        loc = next((f.location for f in unknown if f.atom_type in (t, None)), setup.path)
        out.append(ParticleClass(t, r, rho, loc, origin="user", size_note="given with --radius/--density"))
    return tuple(out)


def _evaluate(contacts: tuple, labels, walls, grid) -> tuple[list, list]:
    """ContactCheck per contact (in order), and what could not be evaluated (for ``incomplete``).

    Each contact is evaluated as the script runs it over the impact speeds x angles x phases of
    ``grid``: with its pair's friction when it runs ``tangential history`` (the spring demdt's kernel
    has) and an angle is > 0; with mu = 0 when it runs ``tangential off`` (no tangential force) or
    ``no_history`` (a capped dashpot demdt has no model of: its normal motion is the same with
    mu = 0, its tangential metrics are not evaluated), and for ``hooke/stiffness`` (its kt, gammat
    are not read). :func:`demdt.recommend` runs once per similarity group
    (:func:`_similarity_key`) on its contact of shortest contact time; the others scale with t_c.
    """
    from ..advisor import recommend
    from ..advisor.cases import Evaluator
    from ..laws import get_law, hertz

    speed_values, phase_values, angle_values = grid["speed_values"], grid["phase_values"], grid["angle_values"]
    v_lo, v_hi = grid["v_range"]
    tgt = 100.0 * grid["target"]
    prepared, groups, missing = [], {}, {}
    for i, c in enumerate(contacts):
        law, p = c.law, c.pair
        lawobj = get_law(law.law)
        spring = law.has_tangential_spring and p.friction > 0.0 and bool(np.any(angle_values > 0.0))
        if spring and law.stiffness is not None:   # hooke/stiffness: k_t, gamma_t are its kt, gammat (not read)
            missing.setdefault("hooke/stiffness", []).append(i)
            spring = False
        run_pair = p if spring else replace(p, friction=0.0)
        names = grid["metrics"] if spring else tuple(n for n in grid["metrics"] if not _is_tangential(n))
        if len(names) < len(grid["metrics"]):
            if law.tangential == "no_history" and p.friction > 0.0:
                missing.setdefault("no_history", []).append(i)
            names = names or ("restitution",)
        consts = lawobj.constants(p, no_tension=law.no_tension, damping="formula",
                                  characteristic_velocity=law.characteristic_velocity, stiffness=law.stiffness)
        cont = lawobj.continuous(p, consts, v_hi)
        t_c = lawobj.contact_time(p, consts, v_hi)
        key = _similarity_key(law, run_pair, names, spring, cont.max_overlap)
        prepared.append((lawobj, run_pair, names, consts, cont, t_c, spring))
        groups.setdefault(key, []).append(i)
    recs = {}
    for key, members in groups.items():
        rep = min(members, key=lambda i: prepared[i][5])
        run_pair, names = prepared[rep][1:3]
        rec = recommend([run_pair], velocity=(v_lo, v_hi), target_error=grid["target"], phase=grid["phase"],
                        speeds=grid["n_speeds"], phases=grid["n_phases"], impact_angle=grid["angle_range"],
                        angles=len(angle_values), metric=",".join(names), rules_table=False,
                        **contacts[rep].law.kwargs())
        for i in members:
            recs[i] = (rec, prepared[i][5] / prepared[rep][5])
    rows = []
    for i, c in enumerate(contacts):
        law, p = c.law, c.pair
        lawobj, run_pair, names, consts, cont, t_c, spring = prepared[i]
        rec, scale = recs[i]
        pr = rec.pairs[0]
        reachable = rec.status == "ok"
        rec_dt = rec.dt_s * scale if reachable else math.nan   # collision error capped at stability, scaled
        ev = Evaluator(run_pair, lawobj, {**law.kwargs(), "stiffness_rule": "liggghts"}, speed_values,
                       angle_values, (0.0, 0.0), phase_values, grid["phase"], names)
        per_speed, worst_angle, worst_metric = _script_errors(ev, c.timestep_s, names, len(angle_values))
        k = int(np.argmax(per_speed))
        worst = float(per_speed[k])
        wstat = "ok" if math.isfinite(worst) else _failed_status(ev, c.timestep_s, k, int(worst_angle[k]))
        if not reachable:
            status = "unreachable"
        elif worst >= tgt:
            status = "too-large"
        elif c.timestep_s > rec_dt:
            status = "marginal"
        else:
            status = "ok"
        t_hertz = hertz.contact_time(p.effective_mass, hertz.hertz_coefficient(
            p.effective_youngs_modulus, p.effective_radius), v_hi)
        ratio = overlap_ratio(cont.max_overlap, p)
        rows.append(ContactCheck(
            label=_contact_label(c, labels, walls), kind=c.kind, class_a=c.occurrences[0].class_a,
            class_b=c.occurrences[0].class_b,
            wall_type=walls[c.occurrences[0].wall].atom_type if c.pair.is_wall else None,
            wall_index=c.occurrences[0].wall, runs=c.runs, law=law.law, no_tension=law.no_tension,
            characteristic_velocity_m_s=law.characteristic_velocity, timestep_s=c.timestep_s,
            restitution=p.restitution, friction=p.friction, speeds_m_s=tuple(float(v) for v in speed_values),
            script_error_percent=tuple(float(x) for x in per_speed), script_worst_error_percent=worst,
            script_worst_speed_m_s=float(speed_values[k]), script_status=wstat, recommended_dt_s=rec_dt,
            recommended_error_percent=rec.predicted_error_percent if reachable else pr.predicted_error_percent,
            binding_speed_m_s=rec.binding.velocity_m_s,
            rayleigh_time_s=p.rayleigh_time, hertz_time_s=t_hertz, contact_time_s=t_c,
            fraction_of_rayleigh=c.timestep_s / p.rayleigh_time, fraction_of_hertz=c.timestep_s / t_hertz,
            max_overlap_ratio=ratio, status=status,
            envelope_speed_m_s=envelope_speed(lambda v: lawobj.continuous(p, consts, v).max_overlap, p, v_hi)
            if ratio > OVERLAP_UNRELIABLE_RATIO else math.nan,
            note="" if reachable else _unreachable_note(law, p, cont, tgt, pr), stiffness_n_m=law.stiffness,
            tangential=law.tangential, tangential_damping=law.tangential_damping,
            tangential_stiffness_ratio=law.tangential_stiffness_ratio, tangential_spring=spring,
            metrics=names, script_worst_angle_deg=float(angle_values[int(worst_angle[k])]),
            script_worst_metric=worst_metric[k], binding_metric=rec.binding.metric,
            binding_angle_deg=rec.binding.impact_angle_deg, stability_limit_s=rec.stability_limit_s * scale))
    incomplete = []
    asked = ", ".join(n for n in grid["metrics"] if _is_tangential(n))
    if "no_history" in missing:
        incomplete.append(
            "tangential no_history (a Coulomb-capped dashpot without a spring, LIGGGHTS "
            f"tangential_model_no_history.h) is not modelled by demdt: the {asked} error of "
            f"{_named(rows, missing['no_history'])} is not checked (their normal motion is, exactly: a fixed normal "
            "does not feel the tangential force)")
    if "hooke/stiffness" in missing:
        incomplete.append(
            "model hooke/stiffness with tangential history: its tangential spring and dashpot (kt, gammat per type "
            "pair) are not read, so the tangential-rotational stability limit" + (f" and the {asked} error" if asked
                                                                                 else "")
            + f" of {_named(rows, missing['hooke/stiffness'])} {'are' if asked else 'is'} not checked (their normal "
            "motion is)")
    return rows, incomplete


def _named(rows, indices) -> str:
    labels = [rows[i].label for i in indices]
    more = len(labels) - LISTED_CONTACTS
    return ", ".join(labels[:LISTED_CONTACTS]) + (f" and {more} more" if more > 0 else "")


def _similarity_key(law, pair, metric_names, spring: bool, max_overlap: float) -> tuple:
    """Contacts with equal keys have the same collision in dimensionless form (lengths over the
    elastic overlap scale, time over the contact time; docs/check.md, 'Similarity'), so their safe
    steps scale with t_c(v_max).

    Head-on (no tangential spring): the law options and the restitution. With the tangential spring
    the stability limit adds the tangential-rotational mode, omega_t^2/omega_n^2 = 3.5 k_t/k_n: k_t/k_n
    is 4 G*/E* (Mindlin) or the law's ratio (in ``law``), so G*/E* joins the key. A tangential metric
    adds what the tangential motion depends on: mu, wall or sphere, the mass split m*/m_a (with the
    lever arm L = R - delta/2 the contact point's mobility 1/m* + L_a^2/I_a + L_b^2/I_b is 3.5/m*
    only at L = R) and delta_max/R_a, delta_max/R_b at v_max (the same at every speed for pairs of one
    law). Ratios are rounded to 10 digits: size classes on a geometric grid give ratios equal to
    round-off, and the answer moves by far less than that.
    """
    key = (law, pair.restitution, metric_names)
    if spring:
        key += (_digits(pair.effective_shear_modulus / pair.effective_youngs_modulus),)
        if any(_is_tangential(n) for n in metric_names):
            key += (pair.friction, pair.is_wall, _digits(pair.effective_mass / pair.mass_a),
                    _digits(max_overlap / pair.radius_a), 0.0 if pair.is_wall else _digits(max_overlap / pair.radius_b))
    return key


def _is_tangential(name: str) -> bool:
    return M.get_metric(name).kind == M.TANGENTIAL_KIND


def _digits(x: float) -> float:
    return float(f"{x:.10g}")


def _script_errors(ev, dt: float, names, n_angles: int):
    """The error (%) of the script's step per impact speed, worst (or mean) over phase and worst over
    angle and the metrics of ``names``; with the angle index and the metric where it is worst. A
    case that did not end cleanly is inf; a speed where no metric applies is NaN."""
    errs = ev.metric_errors([dt], ev.phases, names)
    per = {n: M.worst(e)[0] for n, e in errs.items()}               # (cases, phases) each
    over_phase = {n: (x.mean(axis=1) if ev.phase_mode == "mean" else x.max(axis=1)).reshape(-1, n_angles)
                  for n, x in per.items()}                          # (speeds, angles)
    stack = np.stack([over_phase[n] for n in names])                # (metrics, speeds, angles)
    flat = stack.transpose(1, 0, 2).reshape(stack.shape[1], -1)     # (speeds, metrics x angles)
    arg = np.argmax(np.where(np.isnan(flat), -np.inf, flat), axis=1)
    worst = flat[np.arange(len(flat)), arg]
    worst = np.where(np.isneginf(worst), np.nan, worst)
    return worst, arg % n_angles, [names[a // n_angles] for a in arg]


def _failed_status(ev, dt: float, speed_index: int, angle_index: int) -> str:
    """How the worst case of the script's step ended when it did not end cleanly (collide's status)."""
    case = speed_index * len(ev.angles) + angle_index
    res = ev.collisions([dt], ev.phases, tangential=ev.oblique and any(_is_tangential(n) for n in ev.metrics),
                        cases=np.array([case]))
    return str(res.status[np.unravel_index(int(np.argmin(res.ok)), res.shape)])


def _unreachable_note(law, pair, cont, tgt, pr) -> str:
    """Why no step reaches the target, in terms a LIGGGHTS user can act on."""
    bias = 100.0 * abs(cont.restitution - pair.restitution) / pair.restitution
    if bias >= tgt:
        lf = " with limitForce on" if law.no_tension else ""
        style = get_law(law.law).liggghts_model
        return (f"the {law.law} law (model {style}){lf} gives e = {cont.restitution:.3g} instead of the script's "
                f"{pair.restitution:g} even at dt -> 0 ({_pct(bias, tgt)} off, above the {tgt:g} % target); no step "
                "removes that bias: accept it (a larger --target-error) or calibrate the script's "
                "coefficientRestitution to the e this law gives")
    return (f"error {_pct(pr.predicted_error_percent, tgt)} already at the smallest step tried; the target is below "
            "what any step reaches")


def _overall(rows) -> tuple:
    """(dt, error %, binding contact index) over the contacts: the first contact no step makes safe
    (dt and error NaN), else the one of smallest recommended step."""
    if not rows:
        return math.nan, math.nan, None
    bad = [i for i, r in enumerate(rows) if r.status == "unreachable"]
    if bad:
        return math.nan, math.nan, bad[0]
    idx = min(range(len(rows)), key=lambda i: rows[i].recommended_dt_s)
    return rows[idx].recommended_dt_s, rows[idx].recommended_error_percent, idx


def _reachable_dt(rows) -> float:
    """The smallest safe step of the contacts a step can make safe (NaN when none can)."""
    return min((r.recommended_dt_s for r in rows if r.status != "unreachable"), default=math.nan)


def _validity(rows, binding, v_lo, v_hi) -> Validity | None:
    """The validity envelope of the contacts at the top speed (:func:`contact_validity`), with the
    speed below which every contact is within it (None without contacts)."""
    if not rows:
        return None
    validity = contact_validity([r.max_overlap_ratio for r in rows], [r.label for r in rows], binding,
                                at=f" at {v_hi:g} m/s")
    if validity.status == "unreliable":
        speeds = [r.envelope_speed_m_s for r in rows if not r.max_overlap_ratio <= OVERLAP_UNRELIABLE_RATIO]
        # unknown for one contact outside (no clean rebound): no speed is known to keep every contact within
        speed = min(speeds) if all(map(math.isfinite, speeds)) else math.nan
        hint = _velocity_hint(speed, v_lo)
        validity = with_envelope_speed(validity, speed, hint[:1].upper() + hint[1:])
    return validity


def _velocity_hint(v: float, v_lo: float) -> str:
    """The run that gives a reliable verdict when every collision is slower than ``v``, the envelope speed."""
    if not math.isfinite(v):
        return ""
    scale = 10.0 ** (math.floor(math.log10(v)) - 2)
    top = f"{math.floor(v / scale) * scale:.3g}"    # 3 digits rounded down: the range stays within the envelope
    span = f"{v_lo:g}..{top}" if float(top) > v_lo else top
    return f"if no collision in this script is faster than {top} m/s, run with --velocity {span}"


def _envelope_warning(validity: Validity, status: str, rows, binding, v_lo: float, v_hi: float) -> str:
    """The overlap warning: the envelope's own message or, when a step known to be too large
    outranks it and the step is set by a contact outside the envelope, what that means for the
    step recommended (the script's step is too large either way)."""
    if validity.status == "ok":
        return ""
    inside = binding is not None and rows[binding].max_overlap_ratio <= OVERLAP_UNRELIABLE_RATIO
    if status != "too-large" or validity.reliable or inside:
        return validity.message
    v = validity.reliable_up_to_m_s
    outside = [r.label for r in rows if not r.max_overlap_ratio <= OVERLAP_UNRELIABLE_RATIO]
    named = ", ".join(outside[:LISTED_CONTACTS]) + (f" and {len(outside) - LISTED_CONTACTS} more"
                                                    if len(outside) > LISTED_CONTACTS else "")
    size = (f"the maximum overlap reaches {100 * validity.max_overlap_ratio:.3g} % of the smaller radius at "
            f"{v_hi:g} m/s" if math.isfinite(validity.max_overlap_ratio) else "a collision did not end cleanly")
    hint = _velocity_hint(validity.reliable_up_to_m_s, v_lo)
    return (f"the recommended step comes from a law used outside its validity envelope "
            f"{f'above {v:.3g} m/s' if math.isfinite(v) else f'at {v_hi:g} m/s'} ({size}, above "
            f"{100 * OVERLAP_UNRELIABLE_RATIO:g} %, for {named}); the script's step is too large "
            "either way" + (f"; {hint}" if hint else ""))


def _speed_text(r) -> str:
    """Where the error of the script's step peaks: "at V m/s" (and the impact angle when it is not
    head-on), or "at every speed" when it is flat (a linear law's error does not depend on speed:
    within 1e-6 relative over the speeds checked)."""
    e = np.array(r.script_error_percent)
    if len(e) > 1 and np.all(np.isfinite(e)) and np.ptp(e) <= 1e-6 * np.max(np.abs(e)):
        return "at every speed checked"
    return f"at {r.script_worst_speed_m_s:.3g} m/s" + (f", {r.script_worst_angle_deg:g} deg"
                                                       if r.script_worst_angle_deg else "")


def _unreachable_text(rows) -> str:
    why: dict = {}
    for r in rows:
        if r.status == "unreachable":
            why.setdefault(r.note, []).append(r.label)
    return "; ".join(f"{', '.join(labels)}: {note}" for note, labels in why.items())


def _message(status, rows, rec_dt, reach_dt, grid, incomplete, validity) -> str:
    tgt = 100.0 * grid["target"]
    v_lo, v_hi = grid["v_range"]
    if not rows:
        return "no reliable verdict: " + "; ".join(incomplete)
    if status == "too-large":
        bad = max((r for r in rows if r.status == "too-large"), key=lambda r: r.script_worst_error_percent)
        what = "" if grid["metrics"] == ("restitution",) else f"{bad.script_worst_metric} "
        text = (f"timestep {_fmt(bad.timestep_s)} gives {_pct(bad.script_worst_error_percent, tgt)} {what}error for "
                f"{bad.label} {_speed_text(bad)} (target {tgt:g} %); ")
        if math.isfinite(rec_dt):
            return text + f"use at most {_fmt(rec_dt)}"
        unreachable = _unreachable_text(rows)
        if math.isfinite(reach_dt):
            return (text + f"use at most {_fmt(reach_dt)} for the contacts a step can make safe; no step reaches "
                    f"the target for {unreachable}")
        return text + "and no step reaches the target" + (f": {unreachable}" if unreachable else "")
    if status == "unreachable":
        return "no step reaches the target: " + _unreachable_text(rows)
    worst = max(rows, key=lambda r: r.script_worst_error_percent)
    known = _known_verdict(rows, rec_dt, tgt, v_lo, v_hi, worst)
    if status == "incomplete":
        return "no reliable verdict: " + "; ".join(incomplete) + f". For the contacts it could check: {known}"
    if status == "unreliable":
        return f"no reliable verdict: {validity.message}. Within the law: {known}"
    return known


def _known_verdict(rows, rec_dt, tgt, v_lo, v_hi, worst) -> str:
    if any(r.status == "marginal" for r in rows):
        r = next(r for r in rows if r.status == "marginal")
        return (f"timestep {_fmt(r.timestep_s)} stays below {tgt:g} % at the speeds and phases checked, but "
                f"{r.label} needs at most {_fmt(r.recommended_dt_s)}, the largest step for which every smaller "
                f"step is safe too; the error oscillates with dt, so use at most {_fmt(rec_dt)}")
    speeds = f"{v_lo:g}-{v_hi:g} m/s (worst at the speeds checked " if v_lo != v_hi else f"{v_hi:g} m/s (worst "
    return (f"timestep {_fmt(max(r.timestep_s for r in rows))} keeps the error below {tgt:g} % for all "
            f"{len(rows)} contact(s) at {speeds}"
            f"{_pct(worst.script_worst_error_percent, tgt)}; "
            f"{_fmt(rec_dt)} would still be safe)")


def _liggghts_hertz(runs, classes, labels, user, v_hi) -> list:
    """LIGGGHTS' check/timestep/gran figures per mobile class, from the run where dt/T_H is largest."""
    from ..engines.liggghts import check_timestep_hertz_time

    best: dict = {}
    index = {c: k for k, c in enumerate(classes)}
    for run in runs:
        for c in tuple(run.particle_classes) + user:
            if not run.moves(c) or c.atom_type not in run.materials:
                continue
            k = index[c]
            m = run.material_for(c)
            t_l = check_timestep_hertz_time(m, c.radius, v_hi / 2.0)   # v_rel = 2 v_max = v_hi
            t_c = t_l / LIGGGHTS_HERTZ_FACTOR
            t_r = m.rayleigh_time(c.radius)
            x = LiggghtsHertzCheck(labels[k], k, v_hi, t_l, t_c, t_r, run.timestep_s / t_l, run.timestep_s / t_c,
                                   run.timestep_s / t_r)
            if k not in best or x.fraction_of_liggghts_hertz > best[k].fraction_of_liggghts_hertz:
                best[k] = x
    return [best[k] for k in sorted(best)]


def _laws(rows) -> tuple:
    """The distinct contact laws of the rows, each with the contacts it applies to."""
    used: dict = {}
    kn: dict = {}
    for r in rows:
        key = (r.law, r.no_tension, r.characteristic_velocity_m_s if get_law(r.law).takes_stiffness else None,
               r.stiffness_n_m is not None)
        where = "sphere-sphere contacts" if r.class_b is not None else f"wall type {r.wall_type}"
        used.setdefault(key, {}).setdefault(where, None)
        if r.stiffness_n_m is not None:
            kn.setdefault(key, {}).setdefault(r.stiffness_n_m, None)
    return tuple(ScriptLaw(key[0], key[1], key[2], tuple(where), tuple(sorted(kn.get(key, ()))))
                 for key, where in used.items())


def _velocity_range(velocities, setup, runs, findings) -> tuple[float, float, str]:
    tc = setup.timestep_check
    stated: dict = {}                       # speed (m/s) -> how the script states it
    if tc is not None and tc.vmax > 0:      # LIGGGHTS takes 2 vmax as the relative speed
        stated[2.0 * tc.vmax] = f"2 x the vmax of fix check/timestep/gran ({tc.source_line})"
    for f in findings:
        if f.kind == "speed" and f.value_m_s is not None and not (tc is not None and f.location == tc.source_line):
            stated.setdefault(f.value_m_s, f"{f.message} ({f.location})")
    linear = [r for r in runs if law_takes_stiffness(r.model) or any(law_takes_stiffness(w.model) for w in r.walls)]
    for cv in (r.characteristic_velocity for r in linear if r.characteristic_velocity):
        stated.setdefault(cv, f"characteristicVelocity {cv:g} m/s")
    if velocities is not None:
        lo, hi = velocities
        above = [f"{v:g} m/s: {text}" for v, text in stated.items() if v > hi]
        return lo, hi, "given" + (f"; the script states faster speeds: {'; '.join(above)}" if above else "")
    lo, hi = DEFAULT_SPEED_RANGE
    why = "the paper's default range: flow in chutes and hoppers up to impacts in tumbling mills"
    above = {v: text for v, text in stated.items() if v > hi}
    if above:
        hi = max(above)
        why += f"; raised to {hi:g} m/s for the speeds the script states: " + "; ".join(
            f"{v:g} m/s: {text}" for v, text in above.items())
    return lo, hi, why


def _class_label(k: int, c: ParticleClass) -> str:
    return f"#{k + 1} type {c.atom_type} R={_len(c.radius)}"


def _contact_label(c: ScriptContact, labels, walls) -> str:
    o = c.occurrences[0]
    if o.wall is None:
        return f"{labels[o.class_a]} + {labels[o.class_b]}"
    w = walls[o.wall]
    return f"{labels[o.class_a]} + wall type {w.atom_type} ({w.kind})"


def _fmt(t: float) -> str:
    from ..units import format_quantity

    return "-" if t is None or not math.isfinite(t) else format_quantity(t, "s")


def _len(x: float) -> str:
    from ..units import format_quantity

    return format_quantity(x, "m")


def _pct(x: float, target: float | None = None) -> str:
    """An error in percent: 3 significant digits, or, next to the ``target`` (%) it is compared
    with, 4 and as many more as it takes not to print a value that differs from the target
    as the target itself (5.004 % is never shown as 5 %)."""
    if not math.isfinite(x):
        return "no clean rebound"
    if target is None:
        return f"{x:.3g} %"
    digits = 4
    while float(f"{x:.{digits}g}") == target and x != target and digits < 17:
        digits += 1
    return f"{x:.{digits}g} %"


def format_check(r: ScriptCheck) -> str:
    """The human-readable report printed by ``demdt check``."""
    from .check_report import format_check as fmt

    return fmt(r)
