"""``demdt check SCRIPT [--velocity 0.5..10] [--target-error 5%] [--impact-angle 0..80deg] [--metric ...] [--json]``.

The command-line front end of :func:`demdt.liggghts.check.check_script`: flags parsed into SI
values here, the verdict printed (text or JSON) and returned as the exit code (docs/cli.md).
"""

from __future__ import annotations

import json

from ..errors import DemdtInputError

CHECK_FIELDS = ("velocity", "target_error", "phase", "metric", "speeds", "phases", "impact_angle", "angles")
"""The question options ``demdt check`` takes, the same :class:`~demdt.model.options.RunOptions`
fields and flags as ``demdt recommend``'s (the law and the integrator are the script's)."""


def configure_parser(p) -> None:
    """Add the ``demdt check`` arguments to an argparse (sub)parser."""
    from .args import add_run_arguments

    p.description = ("Check the time step of a LIGGGHTS(R)-PUBLIC 3.x input script: the collision error it "
                     "gives for every pair of particle classes and every class against every wall in every "
                     "run, the step demdt recommends, and LIGGGHTS' own check/timestep/gran figures (its Hertz "
                     "time is 2^0.4 = 1.32 x too long). The script is read, never run. Exit status: 0 safe, "
                     "1 too large or marginal or no safe step, 2 bad input, 3 no reliable verdict, 4 internal "
                     "error (see docs/check.md).")
    p.add_argument("script", help="LIGGGHTS input script, e.g. in.liggghts")
    add_run_arguments(p, CHECK_FIELDS, velocity_help="(default 0.5..10, raised to the speeds the script states)")
    p.add_argument("--radius", help="radius of particles of unknown size (read_restart, read_data, fix pour "
                                    "without sizes), e.g. 2mm; needs --density")
    p.add_argument("--density", help="density of those particles, e.g. 2500 or 2.5g/cm^3")
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="define an index variable, like LIGGGHTS' -var NAME VALUE (repeatable)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    """Run ``demdt check``: the exit code of the verdict (0, 1 or 3); bad input raises DemdtInputError.

    An overlap above the warning limit also goes to stderr as ``demdt check: warning: ...``, as
    every command does (docs/cli.md); stdout and JSON are unaffected.
    """
    from ..liggghts.check import format_check
    from .main import _warn

    result = check_from_args(args)
    if getattr(args, "json", False):
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_check(result))
    if result.validity_message:
        _warn("check", result.validity_message)
    return result.exit_code


def check_from_args(args):
    """The :class:`~demdt.liggghts.check.ScriptCheck` of the parsed ``demdt check`` arguments (also
    used by ``demdt serve``); bad input raises DemdtInputError naming the flag."""
    from ..liggghts.check import check_script
    from ..units import parse_quantity
    from .args import flag_error, run_options_from_args

    opts = run_options_from_args(args, fields=CHECK_FIELDS)
    given = {}
    for flag, unit, example in (("radius", "m", "2mm"), ("density", "kg/m^3", "2500")):
        text = getattr(args, flag, None)
        if text is not None:
            value = parse_quantity(text, unit, name="--" + flag)
            if not value > 0:
                raise DemdtInputError("--" + flag, text, f"must be > 0 {unit}, e.g. {example}")
            given[flag] = (text, value)
    if len(given) == 1:
        (flag, (text, _)), = given.items()
        missing = "density" if flag == "radius" else "radius"
        raise DemdtInputError(f"--{flag}", text, f"given without --{missing}: --radius and --density go together "
                                                 "(size and density of particles of unknown size)")
    radius, density = (given["radius"][1], given["density"][1]) if given else (None, None)
    variables = {name: value for name, value in (getattr(args, "var", None) or [])}
    try:
        result = check_script(args.script, opts.velocity if args.velocity is not None else None, opts.target_error,
                              variables=variables, phase=opts.phase, speeds=opts.speeds, phases=opts.phases,
                              radius=radius, density=density, impact_angle=opts.impact_angle, angles=opts.angles,
                              metric=opts.metric)
    except DemdtInputError as exc:
        raise flag_error(exc) from None
    return result
