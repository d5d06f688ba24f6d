"""LIGGGHTS-PUBLIC 3.8 adapter: writes an input script, runs ``liggghts`` in a subprocess.

Models (LIGGGHTS 3.8.0 sources, see docs/engines.md for the formulas):

* ``hertz-mindlin`` -> ``pair_style gran model hertz tangential history`` (normal_model_hertz.h)
* ``linear`` without a stiffness -> ``model hooke`` (normal_model_hooke.h): the stiffness comes
  from ``characteristicVelocity``
* ``linear`` with a stiffness K -> ``model hooke/stiffness absolute_damping on``
  (normal_model_hooke_stiffness.h) with ``kn`` = K and ``gamman_abs`` = 2 zeta sqrt(m* K)
* ``no_tension`` -> ``limitForce on``
* wall -> ``fix wall/gran ... primitive type 2 xplane X`` (meff = particle mass, R* = R); it counts
  exact touching as contact (``WALL_TOUCHING``)
* oblique runs (``friction`` given): ``tangential history`` with ``coefficientFriction`` = mu,
  ``tangential_damping on|off``; the linear law's k_t is ``kt`` = ratio K with a given stiffness,
  else k_n (ratio 1) or ``ktToKnUser on``, which multiplies by 0.285714286, not 2/7
  (``KT_TO_KN_USER``, normal_model_hooke.h)

Sphere a is atom type 1 with its own material, sphere b (or the wall) type 2 with its own: the
engine forms E* itself (global_properties.cpp createYeff), exactly like demdt.Pair.

Several collisions are run in one process, separated by ``clear`` (start-up costs ~0.4 s).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
import time

from ..errors import DemdtInputError
from ..laws import get_law
from ..laws.tangential import LINEAR_STIFFNESS_RATIO
from .base import CollisionSetup, Engine, EngineTraits, RawRun, TouchingContact, g17

EXECUTABLE_ENV = "DEMDT_LIGGGHTS"
"""Environment variable naming the LIGGGHTS executable (default: ``liggghts`` on PATH)."""

MPIRUN_ENV = "DEMDT_MPIRUN"
"""Environment variable naming the MPI launcher for ``run_input(..., np=N)``. Default: ``mpirun.openmpi``
on PATH, else ``mpirun`` (``--allow-run-as-root`` is Open MPI's flag, and the Debian LIGGGHTS links Open
MPI; a Python environment may put another MPI's ``mpirun`` first on PATH)."""

INSTALL_HINT = ("apt-get update && apt-get install -y --no-install-recommends liggghts "
                "(Debian/Ubuntu package; binary 'liggghts', LIGGGHTS-PUBLIC 3.8.0), "
                f"or set {EXECUTABLE_ENV} to the executable")

_FRICTION = 0.5   # irrelevant for a head-on collision (no tangential motion), but required
KT_TO_KN_USER = 0.285714286
"""k_t/k_n of ``model hooke`` with ``ktToKnUser on`` (normal_model_hooke.h: ``kt *= 0.285714286; //2//7``):
1.0e-9 relative above 2/7, so an engine-exact run must use this number, not 2/7."""
_RESULT_MARK = "DEMDT_CASE"
_CONTACT_MARK = "DEMDT_CONTACT_STEPS"

WALL_TOUCHING = TouchingContact(laws=("linear",), off_grid_phase=0.3819660112501051, touch_phase=1e-6)
"""fix wall/gran counts exact touching (overlap == 0) as contact, and the hooke dashpot is not zero
there (docs/engines.md). Plain validation delays first contact by 0.382 of a step (off the step grid);
the recommended-step check runs phase 0 at phase 1e-6 (the gap moves by 1e-6 of one step's travel)."""

TRAITS = EngineTraits(
    integrator="velocity-verlet",
    integrator_command="nve/sphere",
    damping="formula",
    laws=("linear", "hertz-mindlin"),
    stiffness_rules=("liggghts",),
    stiffness="model hooke: from characteristicVelocity (the liggghts rule); a given K: model "
              "hooke/stiffness with kn = K and gamman_abs = 2 zeta sqrt(m* K)",
    no_tension="limitForce on",
    wall="fix wall/gran primitive xplane with its own atom type and material; m* = m_a, R* = R_a",
    tangential_engine="liggghts",
    tangential="tangential history (elastic cap, shear += vtr dt then projected); hooke: kt = kn, "
               "or 0.285714286 kn with ktToKnUser on, or the given kt",
    wall_touching=WALL_TOUCHING,
)


class LiggghtsEngine(Engine):
    """Runs LIGGGHTS-PUBLIC through its input language in a temporary directory."""

    name = "liggghts"
    install_hint = INSTALL_HINT
    traits = TRAITS

    def __init__(self, executable: str | None = None):
        self._executable = executable

    # -- installation -------------------------------------------------------------------
    @property
    def executable(self) -> str | None:
        exe = self._executable or os.environ.get(EXECUTABLE_ENV) or "liggghts"
        return shutil.which(exe)

    def is_installed(self) -> bool:
        return self.executable is not None

    def version(self) -> str | None:
        exe = self.executable
        if exe is None:
            return None
        with tempfile.TemporaryDirectory(prefix="demdt-liggghts-") as tmp:
            try:
                out = subprocess.run([exe, "-log", "none", "-h"], cwd=tmp, capture_output=True,
                                     text=True, timeout=30, stdin=subprocess.DEVNULL).stdout
            except (OSError, subprocess.TimeoutExpired):
                return None
        m = re.search(r"\(Version ([^,)]*)", out)
        return m.group(1).strip() if m else (out.splitlines()[0] if out else None)

    # -- script -------------------------------------------------------------------------
    def tangential_stiffness_ratio(self, s: CollisionSetup) -> float | None:
        """k_t/K the engine applies in the linear law of ``s`` (None for Hertz or head-on): the
        given ratio with a given stiffness (``kt`` = ratio K), else 1 (``model hooke``) or
        :data:`KT_TO_KN_USER` for a requested 2/7 (``ktToKnUser on``)."""
        ratio = super().tangential_stiffness_ratio(s)
        if ratio is None or s.stiffness_given:
            return ratio
        return 1.0 if ratio == 1.0 else KT_TO_KN_USER

    def _model_args(self, s: CollisionSetup) -> tuple[str, str]:
        """(model selection, settings). A pair style takes both in a row; fix wall/gran wants
        the settings after its own keywords (fix_wall_gran.cpp hands the rest to settings()). The model is
        the law's (:meth:`demdt.laws.LinearLaw.liggghts_model_for`)."""
        settings = f"limitForce {'on' if s.no_tension else 'off'}"
        if s.oblique:
            settings = f"tangential_damping {'on' if s.tangential_damping else 'off'} " + settings
            if not s.stiffness_given and self.tangential_stiffness_ratio(s) == KT_TO_KN_USER:
                settings += " ktToKnUser on"
        if s.stiffness_given:
            settings = "absolute_damping on " + settings
        return f"model {get_law(s.law).liggghts_model_for(s.stiffness_given)} tangential history", settings

    def script(self, s: CollisionSetup, dump_file: str = "final.dump") -> str:
        p = s.pair
        a, b = p.material_a, p.material_b
        e = g17(p.restitution)
        mu = g17(s.friction) if s.oblique else _FRICTION
        ra = p.radius_a
        rb = ra if p.is_wall else p.radius_b
        travel = (abs(s.v_a) + abs(s.v_b) + s.velocity) * s.steps * s.dt
        xlo = -2.0 * ra - travel
        xhi = s.x_b + 2.0 * rb + travel
        yz = 2.0 * max(ra, rb) + (abs(s.vy_a) + abs(s.vy_b) + abs(s.tangential_velocity)) * s.steps * s.dt
        skin = 0.5 * min(ra, rb)
        lines = [
            "units si",
            "atom_style granular",
            "atom_modify map array",
            "boundary m m m",
            "newton off",
            "communicate single vel yes",
            "soft_particles yes",
            "hard_particles yes",
            f"region box block {g17(xlo)} {g17(xhi)} {g17(-yz)} {g17(yz)} {g17(-yz)} {g17(yz)} units box",
            "create_box 2 box",
            f"neighbor {g17(skin)} bin",
            "neigh_modify delay 0",
            f"fix m1 all property/global youngsModulus peratomtype {g17(a.youngs_modulus)} {g17(b.youngs_modulus)}",
            f"fix m2 all property/global poissonsRatio peratomtype {g17(a.poisson_ratio)} {g17(b.poisson_ratio)}",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 2 {e} {e} {e} {e}",
            f"fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}",
        ]
        if s.stiffness_given:  # model hooke/stiffness
            k, c = g17(s.stiffness), g17(s.damping)
            kt = g17(self.tangential_stiffness_ratio(s) * s.stiffness) if s.oblique else k
            lines += [
                f"fix m5 all property/global kn peratomtypepair 2 {k} {k} {k} {k}",
                f"fix m6 all property/global kt peratomtypepair 2 {kt} {kt} {kt} {kt}",
                f"fix m7 all property/global gamman_abs peratomtypepair 2 {c} {c} {c} {c}",
                f"fix m8 all property/global gammat_abs peratomtypepair 2 {c} {c} {c} {c}",
            ]
        elif s.uses_characteristic_velocity:  # model hooke
            lines.append(f"fix m5 all property/global characteristicVelocity scalar {g17(s.characteristic_velocity)}")
        model, settings = self._model_args(s)
        lines += [f"pair_style gran {model} {settings}", "pair_coeff * *", f"timestep {g17(s.dt)}",
                  "create_atoms 1 single 0 0 0 units box",
                  f"set atom 1 diameter {g17(2 * ra)} density {g17(a.density)} vx {g17(s.v_a)}"
                  + s.set_keywords("a", "omegaz")]
        if p.is_wall:
            lines.append(f"fix wall all wall/gran {model} primitive type 2 xplane {g17(s.x_b)} {settings}")
        else:
            lines += [f"create_atoms 2 single {g17(s.x_b)} 0 0 units box",
                      f"set atom 2 diameter {g17(2 * rb)} density {g17(b.density)} vx {g17(s.v_b)}"
                      + s.set_keywords("b", "omegaz")]
        lines += [f"fix integrate all {self.traits.integrator_command}"] + s.contact_counter() + [
            "thermo_style custom step atoms",
            f"thermo {s.steps}",
            f"dump final all custom {s.steps} {dump_file} id x vx y vy omegaz",
            'dump_modify final sort id format "%d %.17g %.17g %.17g %.17g %.17g"',
            f"run {s.steps}",
            f"variable demdt_contact_steps equal f_demdt_contact*{s.steps}",
            f'print "{_CONTACT_MARK} ${{demdt_contact_steps}}"',
        ]
        return "\n".join(lines) + "\n"

    def check_setup(self, setup: CollisionSetup) -> None:
        super().check_setup(setup)
        check_liggghts_inputs(setup)
        ratio = setup.tangential_stiffness_ratio
        if (setup.oblique and setup.uses_characteristic_velocity and ratio is not None
                and ratio not in (1.0, LINEAR_STIFFNESS_RATIO, KT_TO_KN_USER)):
            raise DemdtInputError("tangential_stiffness_ratio", ratio,
                                  "LIGGGHTS model hooke has k_t/k_n = 1 or 2/7 (ktToKnUser); give a stiffness "
                                  "(model hooke/stiffness) for another ratio")

    # -- running ------------------------------------------------------------------------
    def run_input(self, text: str, directory: str, *, timeout: float,
                  input_name: str = "in.demdt", np: int = 1) -> subprocess.CompletedProcess:
        """Write ``text`` to ``directory/input_name`` and run LIGGGHTS on it in ``directory``
        (no log file, no echo; stdout and stderr captured as text). Any input script, not only a
        collision: files it reads or writes are relative to ``directory``. ``np`` > 1 runs it as
        ``mpirun --allow-run-as-root -np NP liggghts ...`` (the launcher of :data:`MPIRUN_ENV`).
        Raises subprocess.TimeoutExpired or OSError like :func:`subprocess.run`, or OSError when
        LIGGGHTS (or mpirun) is not installed."""
        exe = self.executable
        if exe is None:
            raise OSError(f"liggghts is not installed: {INSTALL_HINT}")
        command = [exe, "-in", input_name, "-log", "none", "-echo", "none"]
        if np != 1:
            if isinstance(np, bool) or not isinstance(np, int) or np < 1:
                raise DemdtInputError("np", np, "expected a whole number of MPI processes >= 1")
            mpirun = (shutil.which(os.environ[MPIRUN_ENV]) if os.environ.get(MPIRUN_ENV)
                      else shutil.which("mpirun.openmpi") or shutil.which("mpirun"))
            if mpirun is None:
                raise OSError(f"mpirun is not installed (needed for np = {np}); set {MPIRUN_ENV} to it")
            command = [mpirun, "--allow-run-as-root", "-np", str(np)] + command
        with open(os.path.join(directory, input_name), "w") as fh:
            fh.write(text)
        return subprocess.run(command, cwd=directory, capture_output=True, text=True, errors="replace",
                              timeout=timeout, stdin=subprocess.DEVNULL)

    def _run_scripts(self, setups: list[CollisionSetup], timeout: float) -> list[RawRun]:
        if not setups:
            return []
        raws = self._run_batch(setups, timeout)
        if len(setups) > 1 and any(r.error and not r.timed_out for r in raws):
            # one failing case ends the whole process: rerun each to attribute the error
            deadline = time.monotonic() + timeout
            raws = [self._run_batch([s], max(deadline - time.monotonic(), 1.0))[0] for s in setups]
        return raws

    def _run_batch(self, setups: list[CollisionSetup], timeout: float) -> list[RawRun]:
        if self.executable is None:
            return [RawRun(error=INSTALL_HINT) for _ in setups]
        with tempfile.TemporaryDirectory(prefix="demdt-liggghts-") as tmp:
            parts = []
            for i, s in enumerate(setups):
                if i:
                    parts.append("clear\n")
                parts.append(f'print "{_RESULT_MARK} {i} start"\n')
                parts.append(self.script(s, dump_file=f"case{i}.dump"))
                parts.append(f'print "{_RESULT_MARK} {i} end"\n')
            t0 = time.perf_counter()
            try:
                proc = self.run_input("".join(parts), tmp, timeout=timeout)
            except subprocess.TimeoutExpired:
                return [RawRun(error=f"timed out after {timeout:.0f} s", timed_out=True) for _ in setups]
            except OSError as exc:
                return [RawRun(error=f"cannot run {self.executable}: {exc}") for _ in setups]
            elapsed = time.perf_counter() - t0
            out = proc.stdout + proc.stderr
            loops = _loop_times(out)
            raws = []
            per_case = elapsed / len(setups)
            for i, s in enumerate(setups):
                dump = os.path.join(tmp, f"case{i}.dump")
                ended = f"{_RESULT_MARK} {i} end" in out
                if not ended or not os.path.exists(dump):
                    raws.append(RawRun(error=_error_text(out, proc.returncode), wall_time_s=elapsed))
                    continue
                try:
                    state = _read_final(dump, s.steps)
                except ValueError as exc:
                    raws.append(RawRun(error=str(exc), wall_time_s=elapsed))
                    continue
                xa, va, ya, vya, wa = state[1]
                xb, vb, yb, vyb, wb = state.get(2, (math.nan, 0.0, 0.0, 0.0, 0.0))
                raws.append(RawRun(x_a=xa, x_b=xb, v_a=va, v_b=vb, y_a=ya, y_b=yb, vy_a=vya, vy_b=vyb,
                                   spin_a=wa, spin_b=wb, contact_steps=_contact_steps(out, i), wall_time_s=per_case,
                                   loop_time_s=loops[i] if i < len(loops) else math.nan))
            return raws


def _contact_steps(out: str, case: int) -> int:
    """The contact-step count printed in case ``case``'s part of the output (-1 if absent)."""
    part = out.split(f"{_RESULT_MARK} {case} start", 1)[-1].split(f"{_RESULT_MARK} {case} end", 1)[0]
    m = re.search(_CONTACT_MARK + r" ([0-9.eE+-]+)", part)
    return int(round(float(m.group(1)))) if m else -1


def _loop_times(out: str) -> list[float]:
    """The 'Loop time of X' of each run, in order. The set-up run counts none."""
    return [float(m) for m in re.findall(r"Loop time of ([0-9.eE+-]+)", out)]


def _error_text(out: str, returncode: int) -> str:
    errs = [ln.strip() for ln in out.splitlines() if "ERROR" in ln]
    if errs:
        return errs[0]
    tail = " | ".join(ln.strip() for ln in out.strip().splitlines()[-3:])
    return f"liggghts exited with code {returncode}: {tail}"



def _read_final(path: str, step: int) -> dict[int, tuple[float, ...]]:
    """{atom id: (x, vx, y, vy, omega_z)} from the dump block of time step ``step``."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    blocks = [i for i, ln in enumerate(lines) if ln.startswith("ITEM: TIMESTEP")]
    for i in reversed(blocks):
        if int(lines[i + 1]) != step:
            continue
        n = int(lines[i + 3])
        start = next(j for j in range(i, len(lines)) if lines[j].startswith("ITEM: ATOMS")) + 1
        state = {}
        for ln in lines[start:start + n]:
            f = ln.split()
            state[int(f[0])] = tuple(float(x) for x in f[1:6])
        if 1 not in state:
            raise ValueError("sphere a is missing from the LIGGGHTS dump (lost atom?)")
        return state
    raise ValueError(f"no dump of step {step} in the LIGGGHTS output")


def check_liggghts_inputs(setup: CollisionSetup) -> None:
    """LIGGGHTS' own sanity limits, raised as DemdtInputError before running."""
    p = setup.pair
    for m in (p.material_a, p.material_b):
        if not 0.0 <= m.poisson_ratio <= 0.5:
            raise DemdtInputError("poisson_ratio", m.poisson_ratio, "LIGGGHTS requires 0 <= nu <= 0.5")
    if not 0.05 < p.restitution <= 1.0:
        raise DemdtInputError("restitution", p.restitution, "LIGGGHTS requires 0.05 < e <= 1")
    if setup.uses_characteristic_velocity and setup.characteristic_velocity < 1e-2:
        raise DemdtInputError("characteristic_velocity", setup.characteristic_velocity,
                              "LIGGGHTS requires characteristicVelocity >= 0.01 m/s in SI units")


def check_timestep_hertz_time(material, radius: float, max_speed: float, mesh_speed: float = 0.0) -> float:
    """The Hertz time LIGGGHTS 3.8 ``fix check/timestep/gran`` compares dt with (s).

    fix_check_timestep_gran.cpp, calc_rayleigh_hertz_estims():

        t_H = 2.87 (m^2 / (r_eff Y_eff^2 v_rel))^(1/5),  m = 4/3 pi r^3 rho (the FULL particle
        mass, not m* = m/2),  r_eff = r/2,  Y_eff = E/(2(1 - nu^2)) of a same-type pair,
        v_rel = max(2 v_max, v_max + v_mesh)

    with v_max the largest particle speed at that step (or the fix's ``vmax`` if larger). The
    textbook Hertz time 2.87 (m*^2/(R* E*^2 v))^(1/5) uses m* = m/2; with the full mass this one
    is 4^(1/5) = 1.32 times longer, and 2.87 x 4^(1/5) / (2.9432 (15/16)^(2/5)) = 1.3203 times the
    exact elastic duration of two identical spheres meeting at v_rel.
    """
    y = 1.0 / ((1.0 - material.poisson_ratio**2) / material.youngs_modulus * 2.0)
    m = 4.0 * radius * radius * radius * math.pi / 3.0 * material.density
    v = max(2.0 * max_speed, max_speed + mesh_speed)
    return 2.87 * (m * m / (radius / 2.0 * y * y * v)) ** 0.2


def check_timestep_rayleigh_time(material, radius: float) -> float:
    """The Rayleigh time of ``fix check/timestep/gran`` (s): pi r sqrt(rho/G)/(0.1631 nu + 0.8766),
    G = E/(2(nu + 1)) -- the same as :meth:`demdt.Material.rayleigh_time`."""
    return material.rayleigh_time(radius)
