"""Shared helpers of the LIGGGHTS reader tests: a small complete script and how to parse it."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from demdt import DemdtInputError
from demdt.liggghts import ScriptError, ScriptSetup, parse_script

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "liggghts"
SCRIPTS = Path(__file__).resolve().parent / "scripts" / "reader"
CHECK_CASES = Path(__file__).resolve().parent / "scripts" / "cases"   # pattern scripts, README there


@pytest.fixture(autouse=True)
def no_hang():
    """Every test here must finish quickly: a parse that hangs is a failure, not a stall."""
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def boom(signum, frame):
        raise TimeoutError("LIGGGHTS reader test took longer than 60 s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(60)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def classes(setup: ScriptSetup):
    return [(c.atom_type, c.radius, c.density, c.source_line.line) for c in setup.particle_classes]


def walls(setup: ScriptSetup):
    return [(w.atom_type, w.kind, w.source_line.line) for w in setup.walls]


# A small complete script in which every essential command is used (base of many tests).
BASE_LINES = [
    "units si",                                                                          # 0
    "atom_style sphere",                                                                 # 1
    "region reg block -1 1 -1 1 -1 1 units box",                                         # 2
    "create_box 2 reg",                                                                  # 3
    "fix m1 all property/global youngsModulus peratomtype 2.1e11 2.0e11",                # 4
    "fix m2 all property/global poissonsRatio peratomtype 0.3 0.25",                     # 5
    "fix m3 all property/global coefficientRestitution peratomtypepair 2 0.75 0.7 0.7 0.6",  # 6
    "pair_style gran model hertz tangential history",                                    # 7
    "timestep 1e-5",                                                                     # 8
    "fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant 8000 radius constant 0.02",  # 9
    "fix pdd1 all particledistribution/discrete 32452843 1 pts1 1.0",                    # 10
    "fix w all wall/gran model hertz tangential history primitive type 2 zplane 0.0",    # 11
    "fix integr all nve/sphere",                                                         # 12
]
BASE = "\n".join(BASE_LINES) + "\n"


def parse_lines(tmp_path: Path, lines, name="in.test", **kw) -> ScriptSetup:
    return parse_script(write(tmp_path, name, "\n".join(lines) + "\n"), **kw)


def expect_error(tmp_path: Path, text: str, *fragments: str, line: int | None = None,
                 name: str = "in.bad") -> ScriptError:
    path = write(tmp_path, name, text)
    with pytest.raises(DemdtInputError) as info:
        parse_script(path)
    err = info.value
    msg = str(err)
    assert name in msg, msg
    if line is not None:
        assert f"{name}:{line}:" in msg, msg
    for frag in fragments:
        assert frag in msg, msg
    return err


def contact_pair(r, c):
    """The demdt Pair of contact ``c`` of check result ``r``, rebuilt from its classes (density, radius,
    restitution, friction; E = 50 MPa, nu = 0.3, the test scripts' materials): what check simulated,
    for comparing check's scaled answers with a direct recommend call."""
    from demdt import Material, Pair

    a = r.particle_classes[c.class_a]
    m = Material(a.density, 5e7, 0.3, c.restitution)
    if c.class_b is None:
        return Pair.sphere_wall(m, a.radius, Material(1.0, 5e7, 0.3, c.restitution), restitution=c.restitution,
                                friction=c.friction)
    b = r.particle_classes[c.class_b]
    return Pair.spheres(m, a.radius, Material(b.density, 5e7, 0.3, c.restitution), b.radius,
                        restitution=c.restitution, friction=c.friction)
