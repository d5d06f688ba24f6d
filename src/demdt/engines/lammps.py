"""LAMMPS adapter: ``pair_style granular`` through the LAMMPS Python module.

Models (LAMMPS 22 Jul 2025, GRANULAR package; see docs/engines.md for the formulas):

* ``hertz-mindlin`` -> ``hertz/material E e nu`` with ``damping coeff_restitution``
  (GranSubModNormalHertzMaterial, GranSubModDampingCoeffRestitution)
* ``linear`` -> ``hooke K e`` with ``damping coeff_restitution``; without a stiffness, K is
  LIGGGHTS' hooke rule from the characteristic velocity (LAMMPS has no such rule)
* ``no_tension`` -> ``limit_damping``
* wall -> ``fix wall/gran granular ... xplane NULL X``
* oblique runs (``friction`` given): ``tangential mindlin 8G* x mu`` (Hertz; k_t = 8 G* a, a the
  contact radius; 8 G* of the actual pair given explicitly, as LAMMPS' NULL would mix it from the
  one E, nu) or ``tangential linear_history ratio*K x mu`` (linear, ratio default 2/7), with
  x_gamma,t = 1 (0 with ``tangential_damping=False``)

LAMMPS forms E* from the coefficients of one pair_coeff (or one wall fix) as
E/(2(1 - nu^2)), i.e. as if both bodies were of that material. The adapter therefore passes
E = 2 E* and nu = 0, which gives demdt's E* of the actual pair (any two materials, walls too).

MPI. The PyPI ``lammps`` wheel's liblammps.so needs ``libmpi.so.12``, which the PyPI ``mpich``
wheel installs into ``<sys.prefix>/lib``, a directory the dynamic loader does not search.
:func:`preload_mpi` loads it with ``ctypes.CDLL(path, RTLD_GLOBAL)`` before ``import lammps``
(setting ``LD_LIBRARY_PATH=<sys.prefix>/lib`` before Python starts works too).

By default each batch of collisions runs in a worker subprocess (``python -m
demdt.engines.lammps``): it gives a hard timeout and keeps an engine crash out of the caller.
``LammpsEngine(in_process=True)`` runs in the calling process instead.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib.util
import json
import math
import os
import subprocess
import sys
import time

from ..laws import get_law
from .base import CollisionSetup, Engine, EngineTraits, RawRun, g17

INSTALL_HINT = "pip install lammps==2025.7.22.4.0 mpich  (the LAMMPS Python module and the MPI library it links)"
MPI_LIBRARY_ENV = "DEMDT_MPI_LIBRARY"
"""Environment variable with the full path of the MPI library to preload (default: mpich's libmpi.so.12)."""

TRAITS = EngineTraits(
    integrator="velocity-verlet",
    integrator_command="nve/sphere",
    damping="formula",
    laws=("linear", "hertz-mindlin"),
    stiffness_rules=("liggghts",),
    stiffness="hooke K e: K given, or LIGGGHTS' hooke rule evaluated by demdt (LAMMPS has no such rule)",
    no_tension="limit_damping",
    wall="fix wall/gran granular xplane: E* from the fix's own E, nu (passed as 2 E*, 0); m* = m_a, R* = R_a",
    tangential_engine="lammps",
    tangential="tangential mindlin 8G* x mu (hertz) or linear_history ratio*K x mu (total cap, history "
               "rotated and rescaled, then += vtr dt)",
)
"""LAMMPS' wall does not count exact touching as contact: no touching quirk (tested in test_engines)."""

_MPI_SONAME = "libmpi.so.12"
_mpi_handle = None


def find_mpi_library() -> str | None:
    """Path of the MPI library liblammps.so links (``libmpi.so.12``), or None."""
    env = os.environ.get(MPI_LIBRARY_ENV)
    if env:
        return env if os.path.exists(env) else None
    try:
        from importlib import metadata
        for f in metadata.files("mpich") or []:
            if f.name == _MPI_SONAME:
                path = str(f.locate())
                if os.path.exists(path):
                    return os.path.realpath(path)
    except Exception:  # mpich not installed from PyPI
        pass
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix, sys.exec_prefix)):
        path = os.path.join(prefix, "lib", _MPI_SONAME)
        if os.path.exists(path):
            return path
    return ctypes.util.find_library("mpi")


def preload_mpi() -> str | None:
    """Load the MPI library globally so that ``import lammps`` finds its symbols. Idempotent."""
    global _mpi_handle
    if _mpi_handle is not None:
        return _mpi_handle[0]
    path = find_mpi_library()
    if path is None:
        return None
    try:
        _mpi_handle = (path, ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL))
    except OSError:
        return None
    return path


def _new_lammps():
    preload_mpi()
    from lammps import lammps  # noqa: PLC0415 (needs the MPI preload first)
    return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def run_scripts_here(jobs: list[dict]) -> list[dict]:
    """Run each {"script", "steps", "natoms"} job in this process: one LAMMPS instance, reset with
    ``clear`` between jobs (an instance costs ~30 ms to create, a job of 1000 steps ~3 ms); after a
    failed job the next one gets a fresh instance.

    Returns one dict per job: {"x": [[x, y], ...], "v": [[vx, vy], ...], "omega": [omega_z, ...],
    "contact_steps": n, "loop_time_s": t} (in atom id order) or {"error": text}.
    """
    out = []
    lmp = None
    try:
        for job in jobs:
            try:
                if lmp is None:
                    lmp = _new_lammps()
                else:
                    lmp.command("clear")
                out.append(_run_job(lmp, job))
            except Exception as exc:  # LAMMPS errors arrive as Python exceptions
                out.append({"error": f"{type(exc).__name__}: {exc}".strip()})
                _close(lmp)
                lmp = None
    finally:
        _close(lmp)
    return out


def _run_job(lmp, job: dict) -> dict:
    lmp.commands_string(job["script"])
    t0 = time.perf_counter()
    lmp.command(f"run {int(job['steps'])}")
    loop = time.perf_counter() - t0
    n = lmp.get_natoms()
    if n != job["natoms"]:
        raise RuntimeError(f"{n} atoms left of {job['natoms']} (lost atoms)")
    ids = lmp.numpy.extract_atom("id")[:n].tolist()
    x = lmp.numpy.extract_atom("x")[:n, :2].tolist()
    v = lmp.numpy.extract_atom("v")[:n, :2].tolist()
    w = lmp.numpy.extract_atom("omega")[:n, 2].tolist()
    order = sorted(range(n), key=lambda i: ids[i])
    touching = lmp.extract_fix("demdt_contact", 0, 0)   # global scalar of fix ave/time
    return {"x": [x[i] for i in order], "v": [v[i] for i in order], "omega": [w[i] for i in order],
            "contact_steps": int(round(touching * int(job["steps"]))), "loop_time_s": loop}


def _close(lmp) -> None:
    if lmp is not None:
        try:
            lmp.close()
        except Exception:  # noqa: BLE001 (closing a broken instance)
            pass


class LammpsEngine(Engine):
    """Runs LAMMPS ``pair_style granular`` / ``fix wall/gran granular`` with ``fix nve/sphere``."""

    name = "lammps"
    install_hint = INSTALL_HINT
    traits = TRAITS

    def __init__(self, in_process: bool = False, python: str | None = None):
        self.in_process = bool(in_process)
        self.python = python or sys.executable
        self._version: str | None = None

    def is_installed(self) -> bool:
        return importlib.util.find_spec("lammps") is not None and find_mpi_library() is not None

    def version(self) -> str | None:
        if not self.is_installed():
            return None
        if self._version is None:
            code = ("from demdt.engines.lammps import _new_lammps; L = _new_lammps(); "
                    "print(L.version()); L.close()")
            try:
                res = subprocess.run([self.python, "-c", code], capture_output=True, text=True, timeout=60,
                                     stdin=subprocess.DEVNULL, env=self._env())
                self._version = res.stdout.strip().splitlines()[-1] if res.returncode == 0 else None
            except (OSError, subprocess.TimeoutExpired, IndexError):
                self._version = None
        return self._version

    # -- script -------------------------------------------------------------------------
    def model_args(self, s: CollisionSetup) -> str:
        """The granular model keywords shared by pair_coeff and fix wall/gran: the law's normal model
        (:attr:`demdt.laws.LinearLaw.lammps_normal` and its coefficients), tangential, damping, limit."""
        law = get_law(s.law)
        normal = " ".join([law.lammps_normal] + [g17(x) for x in law.lammps_normal_coefficients(s.pair, s.stiffness)])
        args = f"{normal} {self.tangential_args(s)} damping coeff_restitution"
        return args + (" " + self.traits.no_tension if s.no_tension else "")

    def tangential_args(self, s: CollisionSetup) -> str:
        """The ``tangential`` keywords: zero head-on; oblique, the model of the module docstring."""
        if not s.oblique:
            return "tangential linear_history 0.0 0.0 0.0"
        x_gamma = "1.0" if s.tangential_damping else "0.0"
        law = get_law(s.law)
        kt = law.lammps_tangential_stiffness(s.pair, s.stiffness, self.tangential_stiffness_ratio(s))
        return f"tangential {law.lammps_tangential} {g17(kt)} {x_gamma} {g17(s.friction)}"

    def script(self, s: CollisionSetup) -> str:
        """Everything up to (not including) the ``run`` command."""
        p = s.pair
        a, b = p.material_a, p.material_b
        ra = p.radius_a
        rb = ra if p.is_wall else p.radius_b
        travel = (abs(s.v_a) + abs(s.v_b) + s.velocity) * s.steps * s.dt
        xlo, xhi = -2.0 * ra - travel, s.x_b + 2.0 * rb + travel
        yz = 2.0 * max(ra, rb) + (abs(s.vy_a) + abs(s.vy_b) + abs(s.tangential_velocity)) * s.steps * s.dt
        model = self.model_args(s)
        lines = [
            "units si",
            "atom_style sphere",
            "atom_modify map array",
            "boundary m m m",
            "newton off",
            "comm_modify vel yes",
            f"region box block {g17(xlo)} {g17(xhi)} {g17(-yz)} {g17(yz)} {g17(-yz)} {g17(yz)} units box",
            "create_box 1 box",
            f"neighbor {g17(0.5 * min(ra, rb))} bin",
            "neigh_modify delay 0",
            "pair_style granular",
            f"pair_coeff * * {model}",
            f"timestep {g17(s.dt)}",
            "create_atoms 1 single 0 0 0 units box",
            f"set atom 1 diameter {g17(2 * ra)} density {g17(a.density)} vx {g17(s.v_a)}"
            + s.set_keywords("a", "omega 0.0 0.0"),
        ]
        if p.is_wall:
            lines.append(f"fix wall all wall/gran granular {model} xplane NULL {g17(s.x_b)}")
        else:
            lines += [f"create_atoms 1 single {g17(s.x_b)} 0 0 units box",
                      f"set atom 2 diameter {g17(2 * rb)} density {g17(b.density)} vx {g17(s.v_b)}"
                      + s.set_keywords("b", "omega 0.0 0.0")]
        lines += [f"fix integrate all {self.traits.integrator_command}"] + s.contact_counter() + ["thermo 0"]
        return "\n".join(lines) + "\n"

    # -- running ------------------------------------------------------------------------
    def _env(self) -> dict:
        env = dict(os.environ)
        lib = find_mpi_library()
        if lib:
            d = os.path.dirname(lib)
            env["LD_LIBRARY_PATH"] = d + (os.pathsep + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
        return env

    def _run_scripts(self, setups: list[CollisionSetup], timeout: float) -> list[RawRun]:
        jobs = [{"script": self.script(s), "steps": s.steps, "natoms": 1 if s.is_wall else 2} for s in setups]
        t0 = time.perf_counter()
        if self.in_process:
            outs = run_scripts_here(jobs)
        else:
            try:
                res = subprocess.run([self.python, "-m", "demdt.engines.lammps"], input=json.dumps(jobs),
                                     capture_output=True, text=True, errors="replace", timeout=timeout,
                                     env=self._env())
            except subprocess.TimeoutExpired:
                return [RawRun(error=f"timed out after {timeout:.0f} s", timed_out=True) for _ in setups]
            except OSError as exc:
                return [RawRun(error=f"cannot start the LAMMPS worker: {exc}") for _ in setups]
            outs = _parse_worker(res.stdout)
            if outs is None or len(outs) != len(jobs):
                tail = " | ".join((res.stderr or res.stdout).strip().splitlines()[-3:])
                return [RawRun(error=f"LAMMPS worker failed (exit {res.returncode}): {tail}") for _ in setups]
        per_case = (time.perf_counter() - t0) / max(len(setups), 1)
        raws = []
        for s, o in zip(setups, outs):
            if "error" in o:
                raws.append(RawRun(error=o["error"], wall_time_s=per_case))
                continue
            x, v, w = o["x"], o["v"], o["omega"]
            b = len(x) > 1
            raws.append(RawRun(x_a=x[0][0], x_b=x[1][0] if b else math.nan, v_a=v[0][0],
                               v_b=v[1][0] if b else 0.0, y_a=x[0][1], y_b=x[1][1] if b else 0.0,
                               vy_a=v[0][1], vy_b=v[1][1] if b else 0.0, spin_a=w[0], spin_b=w[1] if b else 0.0,
                               contact_steps=o["contact_steps"],
                               wall_time_s=per_case, loop_time_s=o["loop_time_s"]))
        return raws


_MARK = "DEMDT_LAMMPS_RESULT "



def _parse_worker(stdout: str) -> list[dict] | None:
    for line in reversed(stdout.splitlines()):
        if line.startswith(_MARK):
            try:
                return json.loads(line[len(_MARK):])
            except ValueError:
                return None
    return None


def _worker_main() -> int:
    jobs = json.loads(sys.stdin.read())
    outs = run_scripts_here(jobs)
    sys.stdout.write(_MARK + json.dumps(outs) + "\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(_worker_main())
