"""``run``: a snapshot of the script's state as a :class:`~demdt.liggghts.model.RunState`, and
the final :class:`~demdt.liggghts.model.ScriptSetup` built from all of them.

A run state holds what is active while that run executes: the current ``timestep``, the
pair style's law, the materials (``fix property/global``), the walls (a wall removed later
with ``unfix`` still counts for the runs before), and the particle classes that exist or
can be inserted (cumulative: particles inserted by an earlier run stay). Units are
converted to SI here (``units cgs``). A script without any ``run`` gives one state for its
end, checked with the largest ``timestep`` it sets.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import DemdtInputError
from ..laws import law_takes_stiffness
from ..model.materials import DEFAULT_FRICTION, Material
from .core import LIGGGHTS_DEFAULT_TIMESTEP, MAX_RUN_STATES
from .model import GivenStiffness, Location, ParticleClass, RunState, ScriptSetup, Tangential, WallSpec

# cgs -> SI factors for the quantities the check uses
CGS_TO_SI = {"length": 0.01, "density": 1000.0, "pressure": 0.1, "velocity": 0.01}
# LIGGGHTS 3.8 sanity limits on youngsModulus (global_properties.cpp), in the script's units
_E_LIMITS = {"si": (5e6, 1e9), "cgs": (5e7, 1e10)}


class Snapshots:
    """Mixin of the reader: ``run`` and the result."""

    def factor(self, quantity: str) -> float:
        """Script units -> SI for ``quantity`` (length, density, pressure, velocity)."""
        return CGS_TO_SI[quantity] if self.units and self.units[0] == "cgs" else 1.0

    def cmd_run(self, args, loc):
        self.need(args, 1, loc, "run N [upto] [start N] [stop N] [pre yes|no] [post yes|no] [every M ...]")
        n = self.integer(args[0], loc, "run: number of steps", low=0)
        rest = args[1:]
        upto = "upto" in rest
        if "every" in rest:
            self.note(loc, "run ... every: the commands run between chunks are not read")
        steps = n - self.step if upto else n
        if steps < 0:
            self.fail(loc, f"run {n} upto: the current step {self.step} is already beyond it")
        self.run_count += 1
        if steps == 0:
            self.note(loc, "run of 0 steps: no collision happens; not checked")
            return
        state = self.snapshot(loc, self.context())
        self.step += steps
        key = state.contacts_key()
        if key in self.run_keys:
            return
        self.run_keys.add(key)
        if len(self.runs) >= MAX_RUN_STATES:
            self.fail(loc, f"more than {MAX_RUN_STATES} runs with different contacts; giving up")
        self.runs.append(state)

    def cmd_reset_timestep(self, args, loc):
        if len(args) < 1:
            self.fail(loc, "usage: reset_timestep N")
        self.time_at_step = (self.thermo_keyword("time"), self.step)
        self.step = self.integer(args[0], loc, "reset_timestep", low=0)
        self.time_at_step = (self.time_at_step[0], self.step)

    def context(self) -> str:
        """The loop variables of the current run, e.g. ``"loop r = 0.002 (iteration 2 of 3)"``."""
        parts = []
        for name, var in self.variables.items():
            if var.style in ("index", "loop") and var.num - var.first > 1:
                parts.append(f"{name} = {var.current()} ({var.iteration()})")
        return ("loop " + ", ".join(parts)) if parts else ""

    # -- one state --------------------------------------------------------------------------
    def snapshot(self, loc: Location, context: str, *, end: bool = False) -> RunState:
        if self.units is None:
            self.fail(loc, "no 'units' command: LIGGGHTS then uses lj units, which demdt cannot "
                           "interpret; add 'units si'")
        if self.pair is None:
            self.fail(loc, "no 'pair_style gran' command found; demdt checks granular scripts")
        pair = self.pair
        self.units_used = self.units
        L, RHO = self.factor("length"), self.factor("density")
        P, V = self.factor("pressure"), self.factor("velocity")
        if end and self.timesteps:
            dt, _ = max(self.timesteps, key=lambda x: x[0])
        elif self.timestep is not None:
            dt = self.timestep[0]
        else:
            dt = LIGGGHTS_DEFAULT_TIMESTEP
            self.note(loc, f"no 'timestep' command: LIGGGHTS' default {dt:g} s is checked")

        mobility = self.current_classes(loc, L, RHO)
        classes = list(mobility)
        pair_tangential = Tangential(pair.tangential or "off", pair.tangential_damping, pair.kt_to_kn_user)
        # a wall that names no model takes the pair style's (tangential model included)
        walls = [WallSpec(w.atom_type, w.kind, w.loc, w.model or pair.model, bool(w.limit_force), w.fix_id,
                          self.given_stiffness(w.stiffness, w.loc) if w.model else
                          self.given_stiffness(pair.stiffness, pair.loc),
                          Tangential(w.tangential or "off", w.tangential_damping, w.kt_to_kn_user)
                          if w.model or w.tangential else pair_tangential)
                 for w in self.walls]
        used: dict[int, Location] = {}
        for c in classes:
            used.setdefault(c.atom_type, c.source_line)
        for w in walls:
            used.setdefault(w.atom_type, w.source_line)
        matrix, friction, materials = self.materials(loc, used, classes, P)
        cv = None
        cv_prop = self.properties.get("characteristicVelocity")
        if cv_prop is not None:
            cv = cv_prop.values[0] * V
            if cv <= 0:
                self.fail(cv_prop.loc, f"characteristicVelocity must be > 0, got {cv_prop.values[0]:g}")
            if all(m != "linear" or k is not None for m, k in
                   [(pair.model, pair.stiffness)] + [(w.model, w.stiffness) for w in walls]):
                self.note(cv_prop.loc, "characteristicVelocity is used only by model hooke")
            self.find(cv_prop.loc, "speed", f"characteristicVelocity {cv:g} m/s", cv)
        if self.timestep_check is not None and self.timestep_check.vmax > 0:
            tc = self.timestep_check
            self.find(tc.source_line, "speed", f"check/timestep/gran vmax {tc.vmax * V:g} m/s",
                      tc.vmax * V)
        if self.read_data_loc is not None and not any(p.origin == "set" for p in self.populations):
            self.find(self.read_data_loc, "unknown-particles",
                      "the particles come from read_data/read_restart, whose files demdt never reads: "
                      "their sizes are unknown; give --radius and --density (or 'set type T "
                      "diameter d density rho' after it)")
        return RunState(location=loc, context=context, timestep_s=dt, model=pair.model,
                        limit_force=pair.limit_force, characteristic_velocity=cv,
                        stiffness=self.given_stiffness(pair.stiffness, pair.loc),
                        materials=materials, restitution_matrix=matrix, friction_matrix=friction,
                        particle_classes=tuple(classes), walls=tuple(walls),
                        integrated=bool(self.integrators),
                        tangential=pair_tangential,
                        immobile=frozenset(c for c, moving in mobility.items() if not moving))

    def given_stiffness(self, damping: str | None, loc: Location) -> GivenStiffness | None:
        """The kn and damping matrices of ``model hooke/stiffness`` (``damping`` "absolute" or
        "mass", see :class:`~demdt.liggghts.records.Pair`), in SI; None for the other models.
        ``loc`` is the pair style or wall that names the model."""
        if damping is None:
            return None
        names = ("kn", "gamman_abs" if damping == "absolute" else "gamman")
        # kn: force/length; gamman_abs: force time/length; gamman: 1/time (cgs: dyne/cm = 1e-3 N/m)
        force_per_length = self.factor("pressure") * self.factor("length")
        factors = (force_per_length, force_per_length if damping == "absolute" else 1.0)
        out = []
        for name, f in zip(names, factors):
            prop = self.properties.get(name)
            if prop is None:
                self.fail(loc, f"model hooke/stiffness{' with absolute_damping on' if damping == 'absolute' else ''} "
                               f"needs 'fix property/global {name} peratomtypepair N ...' (LIGGGHTS stops without it)")
            if self.ntypes is not None and prop.ncols < self.ntypes:
                self.fail(prop.loc, f"property/global {name} is {prop.ncols}x{prop.ncols} but create_box "
                                    f"(line {self.box_loc.line}) defines {self.ntypes} atom types")
            n = prop.ncols
            out.append(tuple(tuple(v * f for v in prop.values[a * n:(a + 1) * n]) for a in range(n)))
        return GivenStiffness(out[0], out[1], damping == "absolute")

    def current_classes(self, loc: Location, L: float, RHO: float) -> dict[ParticleClass, bool]:
        """Classes that exist or can be inserted now (added to the cumulative ``inserted``), each
        with whether the integrators active now move it (all but frozen ones when none is)."""
        raw: list[tuple] = []
        if self.any_inserter:
            for ins in self.inserters.values():
                for did in ins.distributions:
                    for tid in self.distribution_templates(did):
                        raw.append(self.template_entry(tid, ins.group))
                for entry in ins.classes:
                    raw.append(entry)
        else:
            for tid in self.fallback_templates():
                raw.append(self.template_entry(tid, "all"))
        for p in self.populations:
            if p.radius is None or (p.density is None and p.mass is None):
                self.note(p.loc, f"atoms of type {p.atom_type} keep LIGGGHTS' default "
                                 + ("diameter 1" if p.radius is None else "")
                                 + (" and " if p.radius is None and p.density is None and p.mass is None else "")
                                 + ("density 1" if p.density is None and p.mass is None else "")
                                 + "; set them with 'set type T diameter d density rho'")
            r = 0.5 if p.radius is None else p.radius
            rho = 1.0 if p.density is None else p.density
            if p.mass is not None:
                rho = p.mass / (4.0 / 3.0 * math.pi * r**3)
                self.note(p.loc, f"atoms of type {p.atom_type}: 'set mass' gives the density "
                                 f"{rho:g} for their radius {r:g}")
            raw.append((p.atom_type, r, rho, p.loc, p.origin, p.size_note, None))
        for t, r, rho, l, origin, size_note, group in raw:
            key = (t, r * L, rho * RHO)
            if key not in self.inserted:
                self.inserted[key] = (l, origin, size_note, group)
        classes = {}
        for (t, r, rho), (l, origin, size_note, group) in self.inserted.items():
            classes[ParticleClass(t, r, rho, l, origin, size_note)] = self.is_mobile(t, group)
        return classes

    def template_entry(self, tid: str, group: str | None) -> tuple:
        tpl = self.templates[tid]
        return (tpl.atom_type, tpl.radius, tpl.density, tpl.loc, "template", tpl.size_note, group)

    def distribution_templates(self, did: str) -> list[str]:
        entries = self.distributions.get(did)
        return [tid for tid, _w in entries[0]] if entries else []

    def fallback_templates(self) -> list[str]:
        """No fix inserts particles: the templates of the distributions (or all templates)."""
        used: list[str] = []
        for did in self.distributions:
            for tid in self.distribution_templates(did):
                if tid not in used:
                    used.append(tid)
        if not self.distributions and self.templates:
            first = next(iter(self.templates.values())).loc
            self.note(first, "no fix particledistribution/discrete uses the particle templates; "
                             "all of them are checked")
            return list(self.templates)
        for tid, tpl in self.templates.items():
            if tid not in used:
                self.note(tpl.loc, f"particle template {tid} is not used by any particle "
                                   "distribution; not checked")
        return used

    def is_mobile(self, atom_type: int, group: str | None) -> bool:
        """False only when no active integrator moves the type for sure, or a freeze holds it
        (with no integrator active: False only for a freeze; :attr:`RunState.integrated` says
        that nothing moves)."""
        def contains(gid: str) -> bool | None:      # None: membership unknown to demdt
            if gid == "all" or gid == group:
                return True
            members = self.groups.get(gid)
            return None if members is None else atom_type in members

        if any(contains(gid) is True for _fid, gid, _l in self.frozen):
            return False
        if not self.integrators:
            return True
        return any(contains(gid) is not False for _fid, gid, _l in self.integrators)

    def materials(self, loc: Location, used: dict, classes: list, P: float) -> tuple[tuple, dict]:
        props = self.properties
        pair = self.pair
        for t, l in used.items():
            if self.ntypes is not None and t > self.ntypes:
                self.fail(l, f"atom type {t} exceeds the {self.ntypes} atom type(s) of create_box")
        need = ["youngsModulus", "poissonsRatio", "coefficientRestitution"]
        hooke = law_takes_stiffness(pair.model) and pair.stiffness is None
        if hooke or any(law_takes_stiffness(w.model) and w.stiffness is None for w in self.walls if w.model):
            need.append("characteristicVelocity")
        given_only = pair.stiffness is not None and all(w.model is None or w.stiffness is not None for w in self.walls)
        if used and given_only and any(name not in props for name in need):
            t, l = next(iter(used.items()))
            self.find(l, "unsupported", "model hooke/stiffness without youngsModulus, poissonsRatio and "
                                        "coefficientRestitution: LIGGGHTS does not need them, but demdt builds each "
                                        "contact (and its Rayleigh and Hertz times) from them; add them for a verdict")
            return (), (), {}
        if used:
            for name in need:
                if name not in props:
                    t, l = next(iter(used.items()))
                    why = " (model hooke needs it)" if name == "characteristicVelocity" else ""
                    self.fail(l, f"atom type {t} is used here but the script has no "
                                 f"'fix property/global {name}'{why}")
        n_types = self.ntypes
        for name in ("youngsModulus", "poissonsRatio"):
            p = props.get(name)
            if p is None:
                continue
            if n_types is not None and len(p.values) < n_types:
                self.fail(p.loc, f"property/global {name} gives {len(p.values)} value(s) but "
                                 f"create_box (line {self.box_loc.line}) defines {n_types} atom types")
            if n_types is not None and len(p.values) > n_types:
                self.find(p.loc, "liggghts-refuses",
                          f"property/global {name} gives {len(p.values)} values for {n_types} atom "
                          "types; LIGGGHTS 3.8 requires exactly one per type")
            for t, l in used.items():
                if t > len(p.values):
                    self.fail(l, f"atom type {t} is used here but property/global {name} "
                                 f"({p.loc}) gives only {len(p.values)} value(s)")
        e_prop = props.get("coefficientRestitution")
        matrix = self.pair_matrix(e_prop, used, lambda e: 0.0 < e <= 1.0, "it must lie in (0, 1]")
        mu_prop = props.get("coefficientFriction")
        friction = self.pair_matrix(mu_prop, used, lambda mu: 0.0 <= mu < math.inf, "it must be finite and >= 0")
        if mu_prop is None and used and matrix:
            t, l = next(iter(used.items()))
            named = [x.tangential for x in [pair] + list(self.walls) if x.tangential]
            if named:
                self.find(l, "liggghts-refuses", f"tangential {named[0]} without 'fix property/global "
                                                 "coefficientFriction': LIGGGHTS 3.8 refuses to run it")
            self.note(l, "no 'fix property/global coefficientFriction': demdt uses the materials' default friction "
                         f"mu = {DEFAULT_FRICTION:g} (a head-on verdict does not depend on it)")
        materials: dict[int, Material] = {}
        first_density: dict[int, float] = {}
        for c in classes:
            first_density.setdefault(c.atom_type, c.density)
        E = props.get("youngsModulus")
        nu = props.get("poissonsRatio")
        if E is not None and nu is not None and matrix:
            self.liggghts_material_limits(E, nu, used)
            n_all = min(len(E.values), len(nu.values), len(matrix))
            for t in range(1, n_all + 1):
                wall_only = t not in first_density
                name = f"type {t}" + (" (wall)" if wall_only and t in used else "")
                try:
                    materials[t] = Material(density=first_density.get(t, 1.0),
                                            youngs_modulus=E.values[t - 1] * P,
                                            poisson_ratio=nu.values[t - 1],
                                            restitution=matrix[t - 1][t - 1], name=name,
                                            **({"friction": friction[t - 1][t - 1]} if t <= len(friction) else {}))
                except DemdtInputError as err:
                    where = {"youngs_modulus": E.loc, "poisson_ratio": nu.loc,
                             "restitution": e_prop.loc,
                             "friction": mu_prop.loc if mu_prop else E.loc}.get(err.parameter, E.loc)
                    if t in used:
                        self.fail(where, f"atom type {t}: {err}")
                    self.note(where, f"atom type {t} is not used and its material is invalid ({err})")
        return matrix, friction, materials

    def pair_matrix(self, prop, used: dict, valid, allowed: str) -> tuple:
        """A per-type-pair property (coefficientRestitution, coefficientFriction) as rows: its size
        against create_box's types and the used types, and ``valid(value)`` for every used pair
        (else an error saying ``allowed``); () when the script does not define it."""
        if prop is None:
            return ()
        n, name, n_types = prop.ncols, prop.name, self.ntypes
        if n_types is not None and n < n_types:
            self.fail(prop.loc, f"property/global {name} is {n}x{n} but create_box "
                                f"(line {self.box_loc.line}) defines {n_types} atom types")
        if n_types is not None and n > n_types:
            self.find(prop.loc, "liggghts-refuses",
                      f"property/global {name} is {n}x{n} for {n_types} atom types; "
                      "LIGGGHTS 3.8 requires N x N for N types")
        for t, l in used.items():
            if t > n:
                self.fail(l, f"atom type {t} is used here but property/global {name} ({prop.loc}) is only {n}x{n}")
        matrix = tuple(tuple(prop.values[a * n:(a + 1) * n]) for a in range(n))
        for a in used:
            for b in used:
                x = matrix[a - 1][b - 1]
                if not valid(x):
                    self.fail(prop.loc, f"{name} between types {a} and {b} is {x:g}; {allowed}")
        return matrix

    def liggghts_material_limits(self, E, nu, used: dict):
        """What LIGGGHTS 3.8's sanity checks refuse (src/global_properties.cpp)."""
        units = self.units[0]
        low, high = _E_LIMITS[units]
        for t in sorted(used):
            if t > len(E.values) or t > len(nu.values):
                continue
            e = E.values[t - 1]
            if e > high and not self.hard_particles:
                self.find(E.loc, "liggghts-refuses",
                          f"youngsModulus {e:g} of type {t}: LIGGGHTS 3.8 refuses E > {high:g} "
                          f"({units}) unless the script says 'hard_particles yes'", atom_type=t)
            if e < low and not self.soft_particles:
                self.find(E.loc, "liggghts-refuses",
                          f"youngsModulus {e:g} of type {t}: LIGGGHTS 3.8 refuses E < {low:g} "
                          f"({units}) unless the script says 'soft_particles yes'", atom_type=t)
            v = nu.values[t - 1]
            if not 0.0 <= v <= 0.5:
                self.find(nu.loc, "liggghts-refuses",
                          f"poissonsRatio {v:g} of type {t}: LIGGGHTS 3.8 requires 0 <= poissonsRatio "
                          "<= 0.5", atom_type=t)

    # -- the result ----------------------------------------------------------------------------
    def result(self) -> ScriptSetup:
        if not self.any_command and not self.undefined:
            self.fail(Location(self.main, 0), "the script is empty (no commands)")
        end = self.last_loc if self.last_loc.line else Location(self.main, 1)
        runs = list(self.runs)
        if not runs:
            state = self.snapshot(end, "", end=True)
            runs = [state]
            if self.run_count == 0:
                self.note(end, "the script has no 'run': its state at the end is checked")
            if len({v for v, _ in self.timesteps}) > 1:
                listing = ", ".join(f"{v:g} s ({self.where(l)})" for v, l in self.timesteps)
                dt_loc = max(self.timesteps, key=lambda x: x[0])[1]
                self.note(dt_loc, f"the script sets several time steps ({listing}); checking the "
                                  f"largest, {state.timestep_s:g} s")
        if not self.any_integrator:
            # the script never integrates: LIGGGHTS would move nothing; check it as if nve/sphere did
            self.note(runs[0].location, "no 'fix nve/sphere' in the whole script: LIGGGHTS would not move "
                                        "the particles; demdt assumes nve/sphere (velocity Verlet)")
            runs = [replace(r, integrated=True) for r in runs]
        else:
            for r in runs:
                if not r.integrated:
                    self.note(r.location, "no integrator (fix nve/sphere) is active during this run: no "
                                          "particle moves, so it has no collisions to check")
        if not any(s.particle_classes for s in runs) and not any(
                f.kind == "unknown-particles" for f in self.findings):
            self.note(end, "the script creates no particles (no particle templates, create_atoms or "
                           "set type ... diameter); nothing to check")
        units, units_loc = self.units_used
        last = runs[-1]
        classes = list(dict.fromkeys(c for s in runs for c in s.particle_classes))
        walls = list(dict.fromkeys(w for s in runs for w in s.walls))
        biggest = max(runs, key=lambda s: s.timestep_s)
        dt_source = self.timestep_source(biggest)
        tc = self.timestep_check
        if tc is not None and units == "cgs":
            tc = tc._replace(vmax=tc.vmax * CGS_TO_SI["velocity"])
        if units == "cgs":
            self.note(units_loc, "units cgs: lengths (cm), densities (g/cm^3), moduli (barye) and "
                                     "velocities (cm/s) converted to SI")
        return ScriptSetup(
            path=self.main, timestep_s=biggest.timestep_s, units=units,
            atom_style=self.atom_style, model=last.model, limit_force=last.limit_force,
            characteristic_velocity=last.characteristic_velocity, materials=last.materials,
            restitution_matrix=last.restitution_matrix, particle_classes=tuple(classes),
            walls=tuple(walls), notes=tuple(self.notes + self.inert_note()),
            source_files=tuple(self.source_files),
            n_atom_types=self.ntypes, integrator="velocity-verlet", timestep_check=tc,
            timestep_source=dt_source, runs=tuple(runs), findings=tuple(self.findings))

    def timestep_source(self, state: RunState) -> Location | None:
        for v, l in reversed(self.timesteps_all):
            if v == state.timestep_s:
                return l
        return None
