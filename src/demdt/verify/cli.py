"""``demdt verify CASE | SCRIPT [--quick] [--observable NAME ...] [--json] [--html DIR] [--jobs N] [--np N]
[--packing-cap]``.

The command-line front end of :func:`demdt.verify.runner.verify`: a built-in case by name
(:mod:`demdt.verify.cases`) or a user's LIGGGHTS script (:mod:`demdt.verify.script`), the flags parsed into
SI values here, every input checked before anything runs, the result printed as a table (default) or JSON,
and the HTML report written whole or not at all. Exit status: the verdict's (docs/verify.md).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys

from ..errors import MISSING, DemdtInputError


def configure_parser(p) -> None:
    """Add the ``demdt verify`` arguments to an argparse (sub)parser."""
    from .ladder import MAX_PARTICLE_STEPS
    from .runner import DEFAULT_TIMEOUT

    p.description = ("Run a many-particle LIGGGHTS simulation at a ladder of time steps (demdt's recommendation, "
                     "2x and 0.5x it, EDEM's 20 % Rayleigh, t_c/50 as the reference) and compare bulk observables "
                     "with the reference within their statistical uncertainty. CASE is a built-in case (see --list) "
                     "or a LIGGGHTS input script. Exit status: 0 demdt's step holds, 1 it differs or is unstable, "
                     "2 bad input, 3 no reliable verdict (see docs/verify.md).")
    p.add_argument("case", nargs="?", help="a built-in case (drum, ...) or a LIGGGHTS input script")
    p.add_argument("--list", action="store_true", help="list the built-in cases and their observables")
    p.add_argument("--quick", action="store_true", help="the short CI run: demdt, 2x and 0.5x (the reference)")
    p.add_argument("--time", help="simulated time per run, e.g. 1.5 or 800ms (default: the case's)")
    p.add_argument("--observable", action="append",
                   help="observable to compare (repeatable or comma-separated; default: all of the case's; for a "
                        "script: a thermo_style custom keyword, e.g. c_rke or v_torque)")
    p.add_argument("--velocity", help="script only: impact speed range for the recommendation, e.g. 0.2..2 "
                                      "(m/s; default 0.5..10)")
    p.add_argument("--packing-cap", action="store_true",
                   help="bed only: cap the ladder's recommendation at the packing's stability limit "
                        "(recommend --packing with the plate's stress as the bed depth)")
    p.add_argument("--target-error", help="admissible collision error of the recommendation (default 5%%)")
    p.add_argument("--jobs", default="1", help="runs of the ladder at the same time (default 1)")
    p.add_argument("--np", default="1", help="MPI processes per run: mpirun --allow-run-as-root -np N liggghts "
                                             "(default 1)")
    p.add_argument("--timeout", help=f"wall-clock limit per run, e.g. 2h (default {DEFAULT_TIMEOUT:g} s)")
    p.add_argument("--json", action="store_true", help="print the result as JSON instead of the table")
    p.add_argument("--html", metavar="DIR", help="write the HTML report with plots (and verify.json) into DIR")
    p.add_argument("--progress", action="store_true", help="a line on stderr after each run (default on a terminal)")
    p.epilog = (f"A ladder above {MAX_PARTICLE_STEPS:.0e} particle-steps is refused before it runs. "
                "Cluster: docs/verify.md.")


def _load_case(target: str, args):
    from .cases import case_class

    if os.path.isfile(target):
        from .script import ScriptCase

        if args.packing_cap:
            _refuse_packing_cap(target)
        from ..model.options import parse_speeds

        velocity = parse_speeds(args.velocity, "--velocity") if args.velocity else None
        return ScriptCase.from_file(target, velocity=velocity, observables=_observables(args))
    if args.velocity:
        raise DemdtInputError("--velocity", args.velocity, "applies to a script only: a built-in case "
                                                           "states its own speed range")
    if os.sep in target or target.endswith((".in", ".liggghts", ".lmp")):
        raise DemdtInputError("script", target, "no such file")
    cls = case_class(target)
    if not args.packing_cap:
        return cls()
    if not _has_packing_cap(cls):
        _refuse_packing_cap(target)
    return cls(packing_cap=True)


def _has_packing_cap(cls) -> bool:
    return "packing_cap" in {f.name for f in dataclasses.fields(cls)}


def _refuse_packing_cap(target: str):
    from .cases import case_class, case_names

    names = [n for n in case_names() if _has_packing_cap(case_class(n))]
    raise DemdtInputError("--packing-cap", target, "applies to the built-in cases with a packing cap: " + ", ".join(names))


def _observables(args) -> list[str] | None:
    if not args.observable:
        return None
    return [w.strip() for text in args.observable for w in text.split(",") if w.strip()]


def run(args) -> int:
    from .. import exitcodes
    from ..engines import get_engine
    from ..model.options import parse_count, parse_target
    from ..units import parse_quantity
    from .cases import case_class, case_names
    from .report import check_output_dir, format_result, write_html
    from .runner import DEFAULT_TIMEOUT, verify

    if args.list:
        for name in case_names():
            cls = case_class(name)
            print(f"{name}: {cls.description}")
            for obs, what in cls.observables.items():
                print(f"    {obs:<10} {what}")
        return 0
    if not args.case:
        raise DemdtInputError("case name", MISSING, "give a built-in case (" + ", ".join(case_names()) +
                              ") or a LIGGGHTS input script; --list shows the cases")
    jobs = parse_count(args.jobs, "--jobs", 1, 64)
    np = parse_count(args.np, "--np", 1, 100000)
    simulated = None
    if args.time is not None:
        simulated = parse_quantity(args.time, "s", name="--time")
        if not simulated > 0:
            raise DemdtInputError("--time", args.time, "must be > 0 s, e.g. 1.5 or 800ms")
    timeout = parse_quantity(args.timeout, "s", name="--timeout") if args.timeout else DEFAULT_TIMEOUT
    if not timeout > 0:
        raise DemdtInputError("--timeout", args.timeout, "must be > 0 s, e.g. 600 or 2h")
    target = parse_target(args.target_error, "--target-error") if args.target_error else None
    if args.html:
        check_output_dir(args.html)
    case = _load_case(args.case, args)
    engine = get_engine("liggghts")
    if not engine.is_installed():
        print(f"demdt verify: liggghts is not installed; install with: {engine.install_hint}", file=sys.stderr)
        return exitcodes.BAD_INPUT
    show = args.progress or sys.stderr.isatty()

    def progress(text):
        print(f"demdt verify: {text}", file=sys.stderr, flush=True)

    kw = {} if target is None else {"target_error": target}
    result = verify(case, quick=args.quick, simulated_time=simulated, observables=_observables(args), jobs=jobs,
                    np=np, timeout=timeout, progress=progress if show else None, **kw)
    if args.html:
        write_html(result, args.html)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_result(result))
    return result.exit_code
