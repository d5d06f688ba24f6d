"""The commands (other than ``fix``) that set what the time step depends on.

Understood: ``units`` (si; cgs converted), ``atom_style``, ``dimension``, ``timestep``,
``region``, ``create_box``, ``create_atoms`` (box, region, single, random), ``set`` (atom,
type, group, region, mol; diameter, density, mass, type, superquadric ``shape`` as its
smallest semi-axis, vx/vy/vz as speeds), ``group`` (type; other styles of unknown
membership), ``read_data``/``read_restart`` (particles of unknown size unless ``set type``
follows), ``pair_style gran model hertz|hooke ...`` (and the LIGGGHTS 2.x
``gran/hertz/history``, ``gran/hooke/history``, ``gran/hooke`` forms), ``pair_coeff``,
``hard_particles``/``soft_particles`` (LIGGGHTS' E limits), ``velocity ... set`` (a speed).
Reported as "unsupported": ``coarsegraining``, ``bond_style``, ``create_bonds``, bonded
atom styles.
"""

from __future__ import annotations

import math
from typing import Any

from .lexer import INT_RE, NAME_RE, is_real
from .model import Location
from .records import (
    GRAN_MODEL_TYPES, MODELS, OLD_PAIR_STYLES, ON_OFF, SET_KEYWORD_NARGS, HERTZ_STIFFNESS_MODEL, LINEAR_STIFFNESS_MODEL,
    Pair, Population,
)

UNIT_STYLES = ("lj", "real", "metal", "si", "cgs", "electron", "micro", "nano")


class Commands:
    """Mixin of the reader: one ``cmd_<name>`` method per understood command."""


    # -- commands: global settings ---------------------------------------------------------------
    def cmd_units(self, args, loc):
        if len(args) != 1:
            self.fail(loc, "usage: units style")
        style = args[0]
        if style not in UNIT_STYLES:
            self.fail(loc, f"unknown units style {style!r}; LIGGGHTS knows " + ", ".join(UNIT_STYLES), style)
        if style not in ("si", "cgs"):
            self.fail(loc, f"units {style} is not supported: demdt reads 'units si' (and converts "
                           "'units cgs'); granular LIGGGHTS scripts should use si", style)
        if self.box_loc is not None:
            self.fail(loc, "units must come before create_box/read_data (LIGGGHTS rule)")
        self.units = (style, loc)

    def cmd_atom_style(self, args, loc):
        self.need(args, 1, loc, "atom_style style [args]")
        self.atom_style = " ".join(args)
        if "bond" in self.atom_style:
            self.find(loc, "unsupported", f"atom_style {self.atom_style}: bonded particles; demdt "
                                          "checks contacts of unbonded spheres only")
        elif args[0] == "superquadric":
            self.note(loc, "atom_style superquadric: each particle is checked as a sphere of its "
                           "smallest semi-axis, as LIGGGHTS' check/timestep/gran does")
            self.note(loc, "atom_style superquadric needs a LIGGGHTS build with the superquadric package: "
                           "builds without it (the Debian/Ubuntu LIGGGHTS-PUBLIC 3.8 package among them) stop "
                           "with 'Invalid atom style'")
        elif args[0] not in ("sphere", "granular", "hybrid"):
            self.note(loc, f"atom_style {args[0]}: demdt treats the particles as spheres")

    def cmd_dimension(self, args, loc):
        if len(args) != 1 or args[0] not in ("2", "3"):
            self.fail(loc, "usage: dimension 2|3")
        if args[0] == "2":
            self.fail(loc, "dimension 2: demdt checks 3d spheres only", "2")

    def cmd_timestep(self, args, loc):
        if len(args) != 1:
            self.fail(loc, "usage: timestep dt")
        dt = self.real(args[0], loc, "timestep", low=0.0)
        self.time_at_step = (self.thermo_keyword("time"), self.step)
        self.timestep = (dt, loc)
        self.timesteps.append((dt, loc))
        self.timesteps_all.append((dt, loc))

    def cmd_region(self, args, loc):
        self.need(args, 2, loc, "region ID style args ...")
        if not NAME_RE.match(args[0]):
            self.fail(loc, f"region ID {args[0]!r} must contain only letters, digits and _", args[0])
        if args[1] == "delete":
            if args[0] not in self.regions:
                self.fail(loc, f"region {args[0]!r} does not exist", args[0])
            self.regions.discard(args[0])
            return
        self.regions.add(args[0])

    def cmd_create_box(self, args, loc):
        self.need(args, 2, loc, "create_box N region-ID")
        if self.box_loc is not None:
            self.fail(loc, f"the simulation box already exists (line {self.box_loc.line})")
        n = self.integer(args[0], loc, "create_box: number of atom types", low=1)
        if args[1] not in self.regions:
            self.fail(loc, f"create_box: region {args[1]!r} is not defined", args[1])
        self.ntypes, self.box_loc = n, loc
        if len(args) > 2:
            self.note(loc, "create_box: extra arguments " + " ".join(args[2:]) + " ignored")

    def _box_required(self, loc, cmd):
        if self.box_loc is None:
            self.fail(loc, f"{cmd} before the simulation box exists (create_box or read_data)")

    def cmd_read_data(self, args, loc):
        self.need(args, 1, loc, "read_data file")
        self.read_data_loc = loc
        if self.box_loc is None:
            self.box_loc = loc
        self.note(loc, "read_data: demdt does not read data files; the sizes of these particles are "
                       "unknown unless 'set type T diameter d density rho' follows")

    def cmd_read_restart(self, args, loc):
        self.need(args, 1, loc, "read_restart file")
        self.read_data_loc = loc
        if self.box_loc is None:
            self.box_loc = loc
        self.note(loc, "read_restart: demdt does not read restart files; the sizes of these particles "
                       "are unknown unless 'set type T diameter d density rho' follows")

    def cmd_group(self, args, loc):
        self.need(args, 2, loc, "group ID style args ...")
        gid, style = args[0], args[1]
        if not NAME_RE.match(gid):
            self.fail(loc, f"group ID {gid!r} must contain only letters, digits and _", gid)
        if style == "delete":
            if gid not in self.groups or gid == "all":
                self.fail(loc, f"cannot delete group {gid!r}", gid)
            del self.groups[gid]
            return
        if style == "type":
            self.need(args, 3, loc, "group ID type T1 T2 ...")
            types: set = set()
            for tok in args[2:]:
                lo, hi = self.type_range(tok, loc)
                types.update(range(lo, hi + 1))
            self.groups[gid] = types
            return
        self.groups[gid] = None   # membership unknown to demdt (region, id, dynamic, ...)

    # -- particles created directly -----------------------------------------------------------
    def cmd_create_atoms(self, args, loc):
        usage = "create_atoms type box|region ID|single x y z|random N seed region-ID [keywords]"
        self.need(args, 2, loc, usage)
        self._box_required(loc, "create_atoms")
        t = self.atom_type(args[0], loc, "create_atoms: atom type")
        style = args[1]
        ids: range | None = None
        if style == "box":
            rest = args[2:]
            self.next_atom_id = None
        elif style == "region":
            self.need(args, 3, loc, usage)
            if args[2] not in self.regions:
                self.fail(loc, f"create_atoms: region {args[2]!r} is not defined", args[2])
            rest = args[3:]
            self.next_atom_id = None
        elif style == "single":
            self.need(args, 5, loc, usage)
            for k, axis in enumerate("xyz"):
                self.real(args[2 + k], loc, f"create_atoms single: {axis}")
            rest = args[5:]
            if self.next_atom_id is not None:
                ids = range(self.next_atom_id, self.next_atom_id + 1)
                self.next_atom_id += 1
        elif style == "random":
            self.need(args, 5, loc, usage)
            count = self.integer(args[2], loc, "create_atoms random: N", low=0)
            self.seed(args[3], loc, "create_atoms random: seed")
            if args[4] != "NULL" and args[4] not in self.regions:
                self.fail(loc, f"create_atoms: region {args[4]!r} is not defined", args[4])
            rest = args[5:]
            if self.next_atom_id is not None:
                ids = range(self.next_atom_id, self.next_atom_id + count)
                self.next_atom_id += count
        else:
            self.fail(loc, f"create_atoms: unknown style {style!r}; usage: {usage}", style)
        i = 0
        while i < len(rest):
            kw = rest[i]
            nval = {"basis": 2, "remap": 1, "units": 1, "all_in": 1, "mol": 2}.get(kw)
            if nval is None:
                self.fail(loc, f"create_atoms: unknown keyword {kw!r}", kw)
            if len(rest) - i - 1 < nval:
                self.fail(loc, f"create_atoms: keyword {kw!r} needs {nval} value(s)", kw)
            i += 1 + nval
        self.populations.append(Population(t, None, None, loc, ids))

    def type_range(self, text: str, loc: Location) -> tuple[int, int]:
        """Parse 'n', '*', '*n', 'n*', 'm*n' (types from 1 to ntypes)."""
        if "*" not in text:
            t = self.atom_type(text, loc)
            return t, t
        lo_s, _, hi_s = text.partition("*")
        if "*" in hi_s:
            self.fail(loc, f"invalid type range {text!r}", text)
        lo = self.integer(lo_s, loc, "type range", low=1) if lo_s else 1
        if hi_s:
            hi = self.integer(hi_s, loc, "type range", low=1)
        elif self.ntypes is not None:
            hi = self.ntypes
        else:
            self.fail(loc, f"type range {text!r} needs the number of atom types (create_box)", text)
        if self.ntypes is not None and hi > self.ntypes:
            self.fail(loc, f"type range {text!r} exceeds the {self.ntypes} atom type(s)", text)
        if lo > hi:
            self.fail(loc, f"empty type range {text!r}", text)
        return lo, hi

    def id_range(self, text: str, loc: Location) -> tuple[int, int | None]:
        if "*" not in text:
            n = self.integer(text, loc, "atom ID", low=1)
            return n, n
        lo_s, _, hi_s = text.partition("*")
        if "*" in hi_s:
            self.fail(loc, f"invalid ID range {text!r}", text)
        lo = self.integer(lo_s, loc, "ID range", low=0) if lo_s else 0
        hi = self.integer(hi_s, loc, "ID range", low=0) if hi_s else None
        return lo, hi

    def cmd_set(self, args, loc):
        usage = "set atom|type|mol|group|region ID keyword value ..."
        self.need(args, 4, loc, usage)
        style, sel = args[0], args[1]
        # read the keyword/value pairs first, so that any malformed value is an error
        changes: list[tuple[str, list[str]]] = []
        kv = args[2:]
        j = 0
        while j < len(kv):
            kw = kv[j]
            if kw == "property/atom":
                # varname followed by its values: take the numbers that follow
                if j + 1 >= len(kv):
                    self.fail(loc, "set: 'property/atom' needs a name and value(s)")
                k = j + 2
                while k < len(kv) and kv[k] not in SET_KEYWORD_NARGS and kv[k] != "property/atom":
                    k += 1
                if k == j + 2:
                    self.fail(loc, "set: 'property/atom' needs at least one value")
                changes.append((kw, kv[j + 1:k]))
                j = k
                continue
            nval = SET_KEYWORD_NARGS.get(kw)
            if nval is None:
                self.fail(loc, f"set: unknown keyword {kw!r}", kw)
            if len(kv) - j - 1 < nval:
                self.fail(loc, f"set: keyword {kw!r} needs {nval} value(s)", kw)
            changes.append((kw, kv[j + 1:j + 1 + nval]))
            j += 1 + nval
        parsed: list[tuple[str, Any]] = []
        speeds: list[float] = []
        for kw, vals in changes:
            if kw == "diameter":
                d = self.value(vals[0], loc, "set: diameter", low=0.0)
                parsed.append(("radius", d / 2.0))
            elif kw == "density":
                parsed.append(("density", self.value(vals[0], loc, "set: density", low=0.0)))
            elif kw == "mass":
                parsed.append(("mass", self.value(vals[0], loc, "set: mass", low=0.0)))
            elif kw == "type":
                parsed.append(("type", self.atom_type(vals[0], loc, "set: type")))
            elif kw == "type/fraction":
                t = self.atom_type(vals[0], loc, "set: type/fraction type")
                self.real(vals[1], loc, "set: type/fraction fraction", low=0.0, low_open=False, high=1.0)
                self.seed(vals[2], loc, "set: type/fraction seed")
                parsed.append(("type/fraction", t))
            elif kw == "shape":
                axes = [self.value(v, loc, "set: shape", low=0.0) for v in vals]
                parsed.append(("shape", min(axes)))
            elif kw in ("vx", "vy", "vz"):
                speeds.append(self.speed_component(vals[0], loc, f"set: {kw}"))
        if speeds and None not in speeds:
            v = math.sqrt(sum(x * x for x in speeds)) * self.factor("velocity")
            self.find(loc, "speed", f"set {style} {sel}: velocity {v:g} m/s", v)
        if not parsed:
            self.skip(loc, "set " + " ".join(kw for kw, _ in changes))
            return
        self._box_required(loc, "set")
        # which populations does the selection pick?
        if style == "type":
            lo, hi = self.type_range(sel, loc)
            chosen = [p for p in self.populations if lo <= p.atom_type <= hi]
            if not chosen and self.read_data_loc is not None:
                for t in range(lo, hi + 1):
                    self.populations.append(Population(t, None, None, loc, None, origin="set"))
                chosen = self.populations[-(hi - lo + 1):]
                self.note(loc, f"set type {sel}: atoms read by line {self.read_data_loc.line} "
                               "are taken to have the sizes set here")
            exact = True
        elif style == "atom":
            lo, hi = self.id_range(sel, loc)
            chosen = [p for p in self.populations if p.ids is not None and p.ids
                      and not (p.ids[-1] < lo or (hi is not None and p.ids[0] > hi))]
            exact = all(p.ids is not None for p in self.populations)
            if chosen and not all(lo <= p.ids[0] and (hi is None or p.ids[-1] <= hi) for p in chosen):
                exact = False
        elif style == "group":
            if sel not in self.groups:
                self.fail(loc, f"set: group {sel!r} is not defined", sel)
            types = self.groups[sel]
            if sel == "all":
                chosen, exact = list(self.populations), True
            elif types is not None:
                chosen, exact = [p for p in self.populations if p.atom_type in types], True
            else:
                chosen, exact = list(self.populations), False
        elif style == "region":
            if sel not in self.regions:
                self.fail(loc, f"set: region {sel!r} is not defined", sel)
            chosen, exact = list(self.populations), False
        elif style == "mol":
            self.id_range(sel, loc)
            chosen, exact = list(self.populations), False
        else:
            self.fail(loc, f"set: unknown style {style!r}; usage: {usage}", style)
        if not chosen:
            self.note(loc, f"set {style} {sel}: no atoms created so far match; nothing changed")
            return
        if not exact:
            # demdt cannot tell which atoms are selected: keep the old particles and add the
            # changed ones as extra particle classes (both are checked)
            copies = [Population(p.atom_type, p.radius, p.density, loc, None, p.mass, p.origin,
                                 p.size_note) for p in chosen]
            self.populations.extend(copies)
            chosen = copies
            self.note(loc, f"set {style} {sel}: demdt cannot tell which atoms this selects; "
                           "the changed particles are checked in addition to the unchanged ones")
        for p in chosen:
            for what, v in parsed:
                if what == "radius":
                    if v == 0.0:
                        self.fail(loc, "set: diameter 0 makes point particles; demdt needs spheres")
                    # LIGGGHTS recomputes the mass from the per-atom density
                    p.radius, p.mass = v, None
                elif what == "density":
                    p.density, p.mass = v, None
                elif what == "mass":
                    p.mass = v
                elif what == "shape":
                    # superquadric semi-axes: the smallest is the radius LIGGGHTS' own time-step
                    # check uses (src/fix_check_timestep_gran.cpp)
                    if v == 0.0:
                        self.fail(loc, "set: shape 0 makes point particles; demdt needs a size")
                    p.radius, p.mass = v, None
                    p.size_note = f"superquadric shape: the smallest semi-axis {v:g} is checked"
                elif what in ("type", "type/fraction"):
                    p.atom_type = v
            p.loc = loc

    # -- pair style --------------------------------------------------------------------------------
    def cmd_pair_style(self, args, loc):
        self.need(args, 1, loc, "pair_style gran model hertz|hooke [tangential ...] [keyword value ...]")
        style = args[0]
        if style in ("gran", "bubble", "gran_bubble"):
            models, i = self.gran_models(args, 1, loc, "pair_style gran")
            model = models.get("model", "hertz")
            kws = self.keyword_pairs(args[i:], loc, "pair_style gran")
        elif style in OLD_PAIR_STYLES:
            model = OLD_PAIR_STYLES[style]
            self.find(loc, "liggghts-refuses", f"pair_style {style} is the LIGGGHTS 1.x-2.x form; "
                                               "LIGGGHTS 3.8 knows only 'pair_style gran model ...'")
            rest = list(args[1:])
            flags = []
            while rest and INT_RE.match(rest[0]):
                flags.append(rest.pop(0))
            if flags:
                self.note(loc, f"pair_style {style}: old LIGGGHTS 1.x flags {' '.join(flags)} ignored")
            models, i = self.gran_models(["-"] + rest, 1, loc, f"pair_style {style}")
            kws = self.keyword_pairs(rest[i - 1:], loc, f"pair_style {style}")
            models.setdefault("model", model)
        elif "stiffness" in style and style.startswith("gran"):
            self.fail(loc, f"pair_style {style} is the LIGGGHTS 1.x-2.x form, which LIGGGHTS 3.8 does not know; "
                           "write 'pair_style gran model hooke/stiffness ...'", style)
        elif style.startswith("hybrid"):
            self.fail(loc, f"pair_style {style} is not supported; demdt checks one 'pair_style gran'", style)
        else:
            self.fail(loc, f"pair_style {style} is not a LIGGGHTS granular pair style "
                           "(expected 'pair_style gran model hertz|hooke ...')", style)
        model_name = models.get("model", "hertz")
        law = self.model_law(model_name, loc)
        limit = self.limit_force(kws, loc)
        self.gran_model_notes(models, kws, loc, "pair_style")
        if self.pair is not None:
            self.note(loc, f"pair_style replaces the one of line {self.pair.loc.line}")
        self.pair = Pair(law, limit, loc, style, self.stiffness_damping(model_name, kws, loc),
                         models.get("tangential", "history" if "history" in style else None),
                         *self.tangential_switches(kws, loc))

    def gran_models(self, args, i, loc, cmd, stop: tuple = ()) -> tuple[dict, int]:
        models: dict[str, str] = {}
        last = -1
        while i < len(args) and args[i] in GRAN_MODEL_TYPES and args[i] not in stop:
            kind = args[i]
            order = GRAN_MODEL_TYPES.index(kind)
            if order <= last:
                self.fail(loc, f"{cmd}: '{kind}' is repeated or out of order; the order is "
                               + " ".join(GRAN_MODEL_TYPES), kind)
            if i + 1 >= len(args):
                self.fail(loc, f"{cmd}: '{kind}' needs a model name", kind)
            models[kind] = args[i + 1]
            last = order
            i += 2
        return models, i

    def model_law(self, name: str, loc: Location) -> str:
        """The demdt law of a LIGGGHTS normal model (``hooke/stiffness``: the linear law with the
        kn and damping of :meth:`stiffness_damping`); ``hertz/stiffness`` is an "unsupported"
        finding and its contacts are not checked."""
        if name in MODELS:
            return MODELS[name]
        if name == LINEAR_STIFFNESS_MODEL:
            return "linear"
        if name == HERTZ_STIFFNESS_MODEL:
            self.find(loc, "unsupported", "model hertz/stiffness: its damping grows with sqrt(overlap) "
                                          "(F = sqrt(R* delta) (kn delta + m* gamman delta_dot)), which no demdt law "
                                          "reproduces; its contacts are not checked")
            return HERTZ_STIFFNESS_MODEL
        self.fail(loc, f"unknown granular model {name!r}; demdt knows model hertz, hooke and "
                       "hooke/stiffness", name)

    def stiffness_damping(self, name: str, kws: dict, loc: Location) -> str | None:
        """``model hooke/stiffness``: "absolute" (``absolute_damping on``: gamman_abs) or "mass"
        (m* gamman); None for the other models."""
        val = kws.get("absolute_damping", "off")
        if val not in ON_OFF:
            self.fail(loc, f"absolute_damping must be 'on' or 'off', got {val!r}", val)
        if name != LINEAR_STIFFNESS_MODEL:
            return None
        return "absolute" if val == "on" else "mass"

    def keyword_pairs(self, rest: list, loc: Location, cmd: str) -> dict[str, str]:
        if len(rest) % 2:
            self.fail(loc, f"{cmd}: keyword {rest[-1]!r} needs a value", rest[-1])
        kws: dict[str, str] = {}
        for k in range(0, len(rest), 2):
            key, val = rest[k], rest[k + 1]
            if is_real(key):
                self.fail(loc, f"{cmd}: expected a keyword, got the number {key!r}", key)
            kws[key] = val
        return kws

    def limit_force(self, kws: dict, loc: Location) -> bool:
        val = kws.get("limitForce", "off")
        if val not in ON_OFF:
            self.fail(loc, f"limitForce must be 'on' or 'off', got {val!r}", val)
        return val == "on"

    def tangential_switches(self, kws: dict, loc: Location) -> tuple[bool, bool]:
        """(``tangential_damping``, ``ktToKnUser``) of a model's keywords: on (default) and off
        (default), as LIGGGHTS' normal models register them."""
        out = []
        for key, default in (("tangential_damping", "on"), ("ktToKnUser", "off")):
            val = kws.get(key, default)
            if val not in ON_OFF:
                self.fail(loc, f"{key} must be 'on' or 'off', got {val!r}", val)
            out.append(val == "on")
        return out[0], out[1]

    def gran_model_notes(self, models: dict, kws: dict, loc: Location, cmd: str):
        if models.get("cohesion", "off") != "off":
            self.note(loc, f"{cmd}: cohesion {models['cohesion']} is ignored by the check")
        if kws.get("viscous", "off") != "off":
            self.note(loc, f"{cmd}: viscous {kws['viscous']} changes the restitution; demdt uses the "
                           "nominal coefficientRestitution")
        if models.get("surface", "default") not in ("default", "sphere"):
            self.note(loc, f"{cmd}: surface {models['surface']}: demdt treats particles as spheres")

    def cmd_pair_coeff(self, args, loc):
        self.need(args, 2, loc, "pair_coeff * *")
        self.skip_inert("pair_coeff")               # granular pair styles take no coefficients

    # -- commands that switch LIGGGHTS checks, sizes, speeds -----------------------------------
    def cmd_hard_particles(self, args, loc):
        if len(args) != 1 or args[0] not in ("yes", "no"):
            self.fail(loc, "usage: hard_particles yes|no")
        self.hard_particles = args[0] == "yes"

    def cmd_soft_particles(self, args, loc):
        if len(args) != 1 or args[0] not in ("yes", "no"):
            self.fail(loc, "usage: soft_particles yes|no")
        self.soft_particles = args[0] == "yes"

    def cmd_coarsegraining(self, args, loc):
        self.find(loc, "unsupported", "coarsegraining scales particle radii by the coarse-graining "
                                      "factor; demdt does not account for it")
        self.find(loc, "liggghts-refuses", "coarsegraining is a command of LIGGGHTS forks; LIGGGHTS-PUBLIC "
                                           "3.8 does not know it")

    def cmd_bond_style(self, args, loc):
        self.find(loc, "unsupported", f"bond_style {' '.join(args)}: bonded particles; demdt checks "
                                      "contacts of unbonded spheres only")

    def cmd_create_bonds(self, args, loc):
        self.cmd_bond_style(args, loc)

    def cmd_velocity(self, args, loc):
        """``velocity group set vx vy vz``: a speed the script states (other styles noted)."""
        self.need(args, 2, loc, "velocity group-ID style args keyword value ...")
        if args[1] == "set" and len(args) >= 5:
            comps = [0.0 if a == "NULL" else self.speed_component(a, loc, "velocity set")
                     for a in args[2:5]]
            if None in comps:
                self.note(loc, "velocity set with per-atom values: its speed is not read")
                return
            v = math.sqrt(sum(c * c for c in comps)) * self.factor("velocity")
            self.find(loc, "speed", f"velocity {args[0]} set: {v:g} m/s", v)
        else:
            self.skip(loc, "velocity " + args[1])

    def speed_component(self, text: str, loc: Location, what: str) -> float | None:
        """|value| of a velocity component; None for an atom-style (per-atom) variable."""
        var = self.variables.get(text[2:]) if text.startswith("v_") else None
        if var is not None and var.style == "atom":
            return None
        return abs(self.value(text, loc, what))
