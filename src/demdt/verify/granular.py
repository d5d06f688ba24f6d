"""Pieces shared by the hopper and packed-bed cases of `demdt verify` (LIGGGHTS 3.8, SI units).

* :func:`script_steps`, :func:`bead_box_lines`, :func:`bead_lines`: a settle-then-run bead script's step
  counts (checked), its opening (SI granular set-up, box, materials, step, gravity) and its beads;
* :func:`material_lines`: the ``fix property/global`` lines of one material for every atom type, the
  Hertz-Mindlin pair style (``pair_style gran model hertz tangential history``), as in the drum case;
* :func:`default_glass`, :func:`lattice_fill`: the cases' glass and their deterministic filling;
* :func:`triangle_mesh`: a :class:`demdt.verify.stl.DrumMesh` (any triangle mesh, ASCII STL) from
  triangles, normals by the right-hand rule;
* :func:`thermo_columns`: the thermo table of a LIGGGHTS log whose header starts with given words;
* :func:`run_case_script`: write files, run a script in a temporary directory through
  :meth:`demdt.engines.liggghts.LiggghtsEngine.run_input` (argument list, timeout), read files back,
  and remove the directory.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass, replace

import numpy as np

from demdt.engines import get_engine
from demdt.errors import DemdtInputError, check_real
from demdt.model.materials import Material
from demdt.model.options import parse_count
from demdt.model.presets import get_preset
from demdt.verify.drum import GRAVITY, HARD_PARTICLES_MODULUS, JITTER, LATTICE_SPACING
from demdt.verify.stl import DrumMesh

__all__ = ["GRAVITY", "material_lines", "triangle_mesh", "thermo_columns", "run_case_script", "ScriptRun",
           "COUNT_LIMIT", "lattice_fill", "default_glass", "script_steps", "bead_box_lines", "bead_lines",
           "MAX_SCRIPT_STEPS"]

COUNT_LIMIT = 10**9
"""The largest count (beads, steps, runs, processes) a case field takes."""


def check_bead_fields(case, min_beads: int) -> None:
    """Validate and set (on the frozen dataclass ``case``) the fields every bead case has: ``material``
    (a Material), ``bead_radius`` (m, > 0), ``n_beads`` (>= ``min_beads``), ``box_width`` (m, >= 8 bead
    radii), ``settle_time`` (s, > 0) and ``seed`` (>= 0); DemdtInputError naming the field otherwise."""
    set_ = lambda k, v: object.__setattr__(case, k, v)
    if not isinstance(case.material, Material):
        raise DemdtInputError("material", case.material, "expected a demdt Material")
    set_("bead_radius", check_real("bead_radius", case.bead_radius, low=0.0))
    set_("n_beads", parse_count(case.n_beads, "n_beads", min_beads, COUNT_LIMIT))
    set_("box_width", check_real("box_width", case.box_width, low=8 * case.bead_radius, low_open=False))
    set_("settle_time", check_real("settle_time", case.settle_time, low=0.0))
    set_("seed", parse_count(case.seed, "seed", 0, COUNT_LIMIT))


def default_glass() -> Material:
    """The ``glass`` preset (rho, nu, mu) with e = 0.9 and Young's modulus reduced to 50 MPa, as DEM
    silo and packed-bed studies do to afford the step (flow rates and packings are insensitive to E)."""
    return replace(get_preset("glass"), youngs_modulus=5e7, restitution=0.9, name="glass-50MPa")


def lattice_fill(n: int, radius: float, width: float, seed: int) -> np.ndarray:
    """(n, 3) m: the lowest points of a cubic lattice of spacing LATTICE_SPACING r (the drum case's) in
    the square [-w/2, w/2]^2 above z = 0, layer by layer, each moved by a uniform jitter of at most
    JITTER r per coordinate from ``numpy.random.default_rng(seed)``: deterministic, without overlaps."""
    r, s = radius, LATTICE_SPACING * radius
    xs = np.arange(-width / 2 + 1.5 * r, width / 2 - 1.5 * r + 1e-12 * s, s)
    if not len(xs):
        raise DemdtInputError("box_width", width, f"too narrow for beads of radius {r:g} m")
    layers = -(-n // len(xs) ** 2)
    grid = [(x, y, 1.5 * r + k * s) for k in range(layers) for x in xs for y in xs]
    pos = np.array(grid[:n])
    rng = np.random.default_rng(seed)
    return pos + rng.uniform(-JITTER * r, JITTER * r, size=pos.shape)


MAX_SCRIPT_STEPS = 50_000_000
"""The most steps (settling + run) a bead case's script may take."""


def script_steps(time_step, simulated_time, sample_interval, settle_time: float) -> tuple[float, int, int, int]:
    """(dt in s, settling steps, run steps, thermo interval in steps) of a script that settles for
    ``settle_time`` s and then runs ``simulated_time`` s, sampled every ``sample_interval`` s (at least
    dt, at most the run); DemdtInputError naming the argument for bad values or above MAX_SCRIPT_STEPS."""
    dt = check_real("time_step", time_step, low=0.0)
    t = check_real("simulated_time", simulated_time, low=0.0)
    ts = check_real("sample_interval", sample_interval, low=dt, low_open=False, high=t)
    settle, steps = max(1, round(settle_time / dt)), max(1, round(t / dt))
    if settle + steps > MAX_SCRIPT_STEPS:
        raise DemdtInputError("time_step", time_step, f"gives {settle + steps} steps; at most 5e7")
    return dt, settle, steps, max(1, round(ts / dt))


def bead_box_lines(log_file: str, material: Material, radius: float, width: float, z_lo: float, z_hi: float,
                   time_step: float) -> list[str]:
    """The opening of a bead case's script: log to ``log_file``, SI granular set-up (serial-safe
    ``newton off``, ghost velocities), a box ``width`` + 2 ``radius`` wide from ``z_lo`` to ``z_hi`` (m),
    two atom types of ``material`` (:func:`material_lines`), the step (s) and gravity along -z."""
    r, w = radius, width
    lines = [f"log {log_file}", "units si", "atom_style granular", "atom_modify map array",
             "boundary f f f", "newton off", "communicate single vel yes",
             f"region domain block {-w / 2 - r:.9g} {w / 2 + r:.9g} {-w / 2 - r:.9g} {w / 2 + r:.9g} "
             f"{z_lo:.9g} {z_hi:.9g} units box",
             "create_box 2 domain", f"neighbor {r:.9g} bin", "neigh_modify delay 0"]
    lines += material_lines(material, material.friction, material.restitution, 2)
    return lines + [f"timestep {time_step:.12g}", f"fix gravi all gravity {GRAVITY} vector 0.0 0.0 -1.0"]


def bead_lines(positions, radius: float, density: float) -> list[str]:
    """One bead of type 1 at each of ``positions`` (m), of ``radius`` (m) and ``density`` (kg/m^3),
    integrated by ``nve/sphere``, with the rotational energy as ``c_rke``."""
    lines = [f"create_atoms 1 single {x:.12g} {y:.12g} {z:.12g} units box" for x, y, z in positions]
    return lines + [f"set group all diameter {2 * radius:.12g}", f"set group all density {density:.12g}",
                    "fix integr all nve/sphere", "compute rke all erotate/sphere"]


def material_lines(material: Material, friction: float, restitution: float, n_types: int) -> list[str]:
    """``hard_particles`` (when E > 1e9 Pa), the material of every atom type and the Hertz-Mindlin pair style."""
    m, n = material, n_types
    lines = ["hard_particles yes"] if m.youngs_modulus > HARD_PARTICLES_MODULUS else []
    return lines + [
        f"fix m1 all property/global youngsModulus peratomtype " + " ".join([f"{m.youngs_modulus:.12g}"] * n),
        f"fix m2 all property/global poissonsRatio peratomtype " + " ".join([f"{m.poisson_ratio:.12g}"] * n),
        f"fix m3 all property/global coefficientRestitution peratomtypepair {n} " + " ".join([f"{restitution:.12g}"] * n * n),
        f"fix m4 all property/global coefficientFriction peratomtypepair {n} " + " ".join([f"{friction:.12g}"] * n * n),
        "pair_style gran model hertz tangential history",
        "pair_coeff * *",
    ]


def triangle_mesh(triangles) -> DrumMesh:
    """A triangle mesh (n, 3, 3) m with unit normals (v1 - v0) x (v2 - v0) / |.|."""
    t = np.asarray(triangles, dtype=float)
    nrm = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return DrumMesh(triangles=t, normals=nrm / np.linalg.norm(nrm, axis=1)[:, None])


def thermo_columns(text: str, header: tuple[str, ...]) -> np.ndarray:
    """The rows (n, len(header)) of every thermo table whose header is ``header`` (case as LIGGGHTS
    prints it, e.g. ``("Step", "Atoms", "KinEng")``); a table ends at its ``Loop time`` line, and other
    lines inside it (warnings) are skipped."""
    rows, inside, k = [], False, len(header)
    for line in text.splitlines():
        words = line.split()
        if tuple(words) == header:
            inside = True
        elif inside and line.startswith("Loop time"):
            inside = False
        elif inside and len(words) == k:
            try:
                rows.append([float(w) for w in words])
            except ValueError:
                pass
    return np.array(rows, dtype=float).reshape(-1, k)


@dataclass(frozen=True)
class ScriptRun:
    """How one LIGGGHTS run ended: status ``ok``, ``failed`` (an ERROR line or a non-zero exit) or
    ``timed-out``; message (the ERROR line); files: the text of each file asked for ("" if absent);
    wall_time_s: the run's wall-clock time, s."""

    status: str
    message: str
    files: dict
    wall_time_s: float
    output: str


def run_case_script(text: str, *, inputs: dict | None = None, outputs: tuple[str, ...] = (), timeout: float,
                    np: int = 1, engine=None, prefix: str = "demdt-case-") -> ScriptRun:
    """Run ``text`` in a temporary directory holding ``inputs`` (file name -> text); read back ``outputs``.

    ``np`` > 1 is passed on to the engine's ``run_input`` (``mpirun -np N``) when it takes one,
    else it is refused (DemdtInputError naming ``np``)."""
    eng = engine if engine is not None else get_engine("liggghts")
    n_proc = parse_count(np, "np", 1, COUNT_LIMIT)
    extra = {}
    if n_proc > 1:
        if "np" not in inspect.signature(eng.run_input).parameters:
            raise DemdtInputError("np", np, "this LIGGGHTS adapter runs serially only (np = 1)")
        extra["np"] = n_proc
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        for name, body in (inputs or {}).items():
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(body)
        t0 = time.perf_counter()
        try:
            proc = eng.run_input(text, tmp, timeout=timeout, **extra)
        except subprocess.TimeoutExpired:
            return ScriptRun("timed-out", f"LIGGGHTS did not finish within {timeout:.0f} s", {}, timeout, "")
        except OSError as exc:
            return ScriptRun("failed", str(exc), {}, float("nan"), "")
        wall = time.perf_counter() - t0
        files = {}
        for name in outputs:
            path = os.path.join(tmp, name)
            files[name] = ""
            if os.path.exists(path):
                with open(path, errors="replace") as fh:   # a blown-up run can write garbage bytes
                    files[name] = fh.read()
    out = proc.stdout + proc.stderr
    if proc.returncode != 0 or "ERROR" in out:
        err = next((ln.strip() for ln in out.splitlines() if "ERROR" in ln), f"exit status {proc.returncode}")
        return ScriptRun("failed", err, files, wall, out)
    return ScriptRun("ok", "", files, wall, out)
