"""LIGGGHTS input scripts: the reader (never runs a script; :mod:`demdt.liggghts.reader` and
its modules) and ``demdt check`` (:mod:`demdt.liggghts.check`)."""

from .formula import evaluate_formula
from .model import (
    FINDING_KINDS, Finding, GivenStiffness, Location, ParticleClass, RunState, ScriptError, ScriptSetup,
    Tangential, TimestepCheck, WallSpec,
)
from .reader import parse_script, parse_text

__all__ = [
    "FINDING_KINDS", "Finding", "GivenStiffness", "Location", "ParticleClass", "RunState", "ScriptError",
    "ScriptSetup", "Tangential", "TimestepCheck", "WallSpec", "evaluate_formula", "parse_script", "parse_text",
]
