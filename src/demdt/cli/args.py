"""The command-line flags every subcommand shares, and their translation into model objects.

Flags are text; this module turns them into :class:`demdt.Material`, radii, a
:class:`demdt.model.contactset.ContactSet` and :class:`demdt.model.options.RunOptions` (units parsed by :mod:`demdt.units`, values by
the shared parsers of :mod:`demdt.model.options`). Everything returned is SI. Every error names
the flag the user typed (``--target-error``, not ``target_error``).
"""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import DemdtInputError
from ..model.materials import PAPER_STEEL, Material
from ..model.options import (DEFAULT_ANGLE_RANGE, DEFAULT_ANGLES, DEFAULT_METRICS, LAW_FIELDS, MAX_ANGLES, MAX_PHASES,
                             MAX_SPEEDS, RunOptions, parse_count)
from ..model.contactset import DEFAULT_BINS, MAX_BINS, ContactSet, spaced_sizes
from ..model.vocab import DAMPING_RULES, INTEGRATORS, LAWS, METRICS, STIFFNESS_RULES

RUN_FLAGS = {"law": "--model", "stiffness": "--stiffness", "stiffness_rule": "--stiffness-rule",
             "characteristic_velocity": "--characteristic-velocity", "integrator": "--integrator",
             "no_tension": "--no-tension", "damping": "--damping", "target_error": "--target-error",
             "velocity": "--velocity", "phase": "--phase", "metric": "--metric", "speeds": "--speeds",
             "phases": "--phases", "impact_angle": "--impact-angle", "angles": "--angles", "spin_a": "--spin-a",
             "spin_b": "--spin-b"}
"""The flag of each :class:`RunOptions` field (its argparse ``dest`` is the flag without dashes)."""
# issue 10, the packing cap of `recommend` (demdt.advisor.packing): its flags and their arguments
PACKING_FLAGS = {"packing_depth": "--packing", "static_overlap": "--static-overlap", "coordination": "--coordination"}
RUN_FLAGS.update(PACKING_FLAGS)


def add_packing_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("packed bed: cap the step at the packing's stability limit (Hertz-Mindlin)")
    g.add_argument("--packing", metavar="DEPTH", help="bed depth, e.g. 0.5m: static overlaps from the bed's weight")
    g.add_argument("--static-overlap", metavar="X", help="the contacts' largest static overlap instead, e.g. 2um")
    g.add_argument("--coordination", metavar="N", help="contacts per particle (default 6)")


_FLAG_FOR = {**RUN_FLAGS, "setup": "--config", "pair": "--radius", "dt_s": "--dt"}


CASE_FLAGS = ("--material", "--density", "--youngs-modulus", "--poisson-ratio", "--restitution", "--friction",
              "--wall", "--wall-material", "--radius", "--diameter")
"""The flags that describe the bodies (materials, sizes, walls): a TOML setup gives these itself."""


def add_material_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("material (default: the paper's steel, 8000 kg/m^3, 210 GPa, 0.3, e 0.75, mu 0.57)")
    g.add_argument("--material", help="material preset (see `demdt materials`), e.g. steel, glass, quartz")
    g.add_argument("--density", help="density, e.g. 7850 or 7.85g/cm^3 (overrides the preset)")
    g.add_argument("--youngs-modulus", help="Young's modulus, e.g. 210GPa (overrides the preset)")
    g.add_argument("--poisson-ratio", help="Poisson's ratio in (-1, 0.5] (overrides the preset)")
    g.add_argument("--restitution", help="coefficient of restitution in (0, 1], e.g. 0.75 (overrides the preset)")
    g.add_argument("--friction", help="Coulomb coefficient of sliding friction mu >= 0, e.g. 0.3 (overrides the "
                                      "preset; against another --wall-material the pair takes sqrt(mu mu_wall); "
                                      "no effect on a head-on collision)")
    g.add_argument("--wall", action="store_true", help="add sphere-wall contacts (flat wall)")
    g.add_argument("--wall-material", help="material preset of the wall (default: the particles')")


def add_size_arguments(p: argparse.ArgumentParser, *, allow_range: bool) -> None:
    help_r = ("particle radius, e.g. 3cm; repeat for several classes" +
              ("; a range 2cm..8cm is a size distribution (see --bins)" if allow_range else ""))
    p.add_argument("--radius", action="append", help=help_r + " (default 3cm)")
    p.add_argument("--diameter", action="append", help="particle diameter instead of --radius")
    if allow_range:
        p.add_argument("--bins", default=str(DEFAULT_BINS), help=f"sizes a radius range is split into, geometric "
                                                                 f"(default {DEFAULT_BINS}, at most {MAX_BINS})")
    else:
        p.add_argument("--radius-b", help="radius of the second sphere (default: the same)")


def add_law_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("contact law and integrator")
    g.add_argument("--model", "--law", dest="model", help=LAWS.listing("hertz-mindlin"))
    g.add_argument("--stiffness", help="linear law: explicit normal stiffness, e.g. 2e7N/m")
    g.add_argument("--stiffness-rule", help="linear law: " + STIFFNESS_RULES.listing("liggghts"))
    g.add_argument("--characteristic-velocity", help="linear law, liggghts rule: LIGGGHTS characteristicVelocity "
                                                     "(default: the top of the speed range)")
    g.add_argument("--integrator", help=INTEGRATORS.listing("velocity-verlet") + "; LIGGGHTS and LAMMPS integrate "
                                                                                  "with velocity-verlet")
    g.add_argument("--no-tension", action="store_true", default=None,
                   help="clamp the contact force at >= 0 (LIGGGHTS limitForce on)")
    g.add_argument("--damping", help=DAMPING_RULES.listing("formula") + " (eq 10, as the engines damp; or zeta "
                                                                         "that reproduces e exactly)")


QUESTION_FIELDS = ("velocity", "target_error", "phase", "metric", "speeds", "phases", "impact_angle", "angles",
                   "spin_a", "spin_b")
"""The :class:`RunOptions` fields of the time-step question itself (not of the law)."""


def add_run_arguments(p: argparse.ArgumentParser, fields: tuple[str, ...] = QUESTION_FIELDS, *,
                      velocity_help: str = "(default 0.5..10)") -> None:
    """The options of the time-step question (speeds, target, phase, metric, grid sizes), or the
    ``fields`` of them a command takes; ``velocity_help`` says what the default speed range is."""
    helps = {
        "velocity": f"impact speed range, e.g. 0.5..10 (m/s) or one speed {velocity_help}",
        "target_error": "admissible error, e.g. 5%% or 0.05 (default 5%%)",
        "phase": "worst (default), mean, or a fixed contact phase in [0, 1) (0 = the paper)",
        "metric": "the error(s) the step is held to, one or a comma-separated list: " + METRICS.listing(
            DEFAULT_METRICS) + "; recommend also reports every metric's error at its step",
        "speeds": f"speeds over the range, geometric (default 5, at most {MAX_SPEEDS})",
        "phases": f"contact phases k/N (default 24, at most {MAX_PHASES})",
        "impact_angle": f"impact angles from the normal, a range lo..hi or one angle in [0, 90) degrees, e.g. "
                        f"0..80deg or 0.5rad (default {DEFAULT_ANGLE_RANGE[0]:g}..{DEFAULT_ANGLE_RANGE[1]:g}deg; "
                        "0 = head-on); --velocity is then the impact speed |V|",
        "angles": f"impact angles over the range, evenly spaced (default {DEFAULT_ANGLES}, at most {MAX_ANGLES})",
        "spin_a": "initial spin of sphere a about +z, e.g. 100rad/s or 600rpm (default 0)",
        "spin_b": "initial spin of sphere b about +z (sphere pairs only; default 0)",
    }
    for name in fields:
        p.add_argument(RUN_FLAGS[name], help=helps[name])


def flag_error(exc: DemdtInputError) -> DemdtInputError:
    """Name the command-line flag instead of the Python argument (``dt_fraction`` -> ``--dt-fraction``).

    Flags, TOML key paths (``classes[2].radius``) and script locations pass unchanged.
    """
    p = str(exc.parameter)
    if p.startswith("-") or any(ch in p for ch in ".[]:/ "):
        return exc
    return exc.renamed(_FLAG_FOR.get(p, "--" + p.replace("_", "-")))


def run_options_from_args(args: argparse.Namespace, base: RunOptions | None = None, *,
                          fields: tuple[str, ...] = tuple(RUN_FLAGS)) -> RunOptions:
    """``base`` (default: the defaults; e.g. a TOML setup's) with the ``fields`` given as flags."""
    given: dict[str, Any] = {}
    for name in fields:
        value = getattr(args, RUN_FLAGS[name].lstrip("-").replace("-", "_"), None)
        if value is not None:
            given[name] = value
    try:
        return (base or RunOptions()).updated(given)
    except DemdtInputError as exc:
        raise flag_error(exc) from None


def law_options_from_args(args: argparse.Namespace, base: RunOptions | None = None) -> RunOptions:
    """``base`` with the contact-law and integrator flags (the options :func:`demdt.collide` takes)."""
    return run_options_from_args(args, base, fields=LAW_FIELDS)


def material_from_args(args) -> Material:
    from ..model.presets import get_preset
    from ..units import parse_quantity

    try:
        base = get_preset(args.material) if args.material else PAPER_STEEL
    except DemdtInputError as exc:
        raise exc.renamed("--material") from None
    kw = dict(density=base.density, youngs_modulus=base.youngs_modulus, poisson_ratio=base.poisson_ratio,
              restitution=base.restitution, friction=base.friction, name=base.name)
    for flag, unit in (("density", "kg/m^3"), ("youngs_modulus", "Pa"), ("poisson_ratio", "1"),
                       ("restitution", "1"), ("friction", "1")):
        text = getattr(args, flag, None)
        if text is not None:
            kw[flag] = parse_quantity(text, unit, name="--" + flag.replace("_", "-"))
            if kw["name"] == base.name and args.material is None:
                kw["name"] = "custom"
    try:
        return Material(**kw)
    except DemdtInputError as exc:
        raise flag_error(exc) from None


def wall_material_from_args(args) -> Material | None:
    from ..model.presets import get_preset

    try:
        return get_preset(args.wall_material) if getattr(args, "wall_material", None) else None
    except DemdtInputError as exc:
        raise exc.renamed("--wall-material") from None


def radii_from_args(args, *, allow_range: bool) -> list[float]:
    """Radii (m) from --radius/--diameter (repeatable; ranges expanded geometrically into --bins sizes)."""

    from ..units import parse_quantity, parse_range

    items = [(t, 1.0, "--radius") for t in (args.radius or [])] + [(t, 0.5, "--diameter") for t in (args.diameter or [])]
    if not items:
        return [0.03]
    out = []
    for text, scale, flag in items:
        if allow_range and ".." in str(text):
            lo, hi = parse_range(text, "m", name=flag)
            bins = parse_count(args.bins, "--bins", 1, MAX_BINS)
            vals = [lo] if lo == hi else spaced_sizes(lo, hi, bins)
        else:
            vals = [parse_quantity(text, "m", name=flag)]
        for v in vals:
            r = v * scale
            if not r > 0:
                raise DemdtInputError(flag, text, "must be a positive length, e.g. 3cm")
            out.append(r)
    return out


def contact_set_from_args(args, *, allow_range: bool) -> ContactSet:
    """The size classes of --radius/--diameter in the --material, every class-class contact (like-like
    included) and, with --wall, every class-wall contact (:meth:`ContactSet.of_sizes`)."""
    return ContactSet.of_sizes(material_from_args(args), radii_from_args(args, allow_range=allow_range),
                               wall_material_from_args(args), wall=bool(getattr(args, "wall", False)))
