"""The ``fix`` commands the time step depends on.

Understood: ``property/global`` (youngsModulus, poissonsRatio, coefficientRestitution, coefficientFriction,
characteristicVelocity; other properties noted), ``particletemplate/sphere`` (constant, and
the 2.x-3.6 uniform/gaussian/lognormal forms at the smallest value they can produce),
``particledistribution/discrete[/massbased|/numberbased]``, ``insert/*`` (the distributions
they insert, their ``vel``), ``pour`` (the 1.x-2.x insertion: smallest ``diam`` and
``dens``), ``mesh/surface*``, ``wall/gran`` (primitive planes and cylinders, meshes; 2.x
``wall/gran/<model>`` forms; each wall with its own law and limitForce),
``check/timestep/gran``, ``nve/sphere`` and other ``nve*`` integrators (which groups move),
``freeze``, ``move/mesh`` (linear and wiggle speeds), ``dt/reset`` (noted).
Reported as "unsupported" (they change sizes or stiffness during the run): ``scale/diameter``,
``adapt`` on diameters or contact properties, ``insert/pack/face`` (resolved CFD-DEM
particles), bond fixes, multisphere and superquadric templates. Fixes that cannot affect the
step (``records.INERT_FIX_STYLES``: output, gravity, bookkeeping) are skipped and named once in
a summary note; every other fix is noted on its line and skipped.
"""

from __future__ import annotations

import math
from pathlib import Path

from .lexer import INT_RE, NAME_RE, is_real
from .model import Location, TimestepCheck
from .records import (
    INERT_FIX_PREFIXES, INERT_FIX_STYLES, INERT_PROPERTIES, OLD_PAIR_STYLES, PRIMITIVES, Inserter,
    Property, Template, Wall,
)


class Fixes:
    """Mixin of the reader: ``fix``, ``unfix`` and one handler per understood fix style."""

    # -- fixes ----------------------------------------------------------------------------------
    def cmd_fix(self, args, loc):
        self.need(args, 3, loc, "fix ID group-ID style args ...")
        fid, group, style = args[0], args[1], args[2]
        if self.box_loc is None and style != "property/atom":
            self.fail(loc, f"fix {fid}: fix command before the simulation box exists "
                           "(create_box or read_data); LIGGGHTS rejects this")
        if not NAME_RE.match(fid):
            self.fail(loc, f"fix ID {fid!r} must contain only letters, digits and _", fid)
        if group not in self.groups:
            self.fail(loc, f"fix {fid}: group {group!r} is not defined", group)
        if fid in self.fixes:
            old_style, old_loc = self.fixes[fid]
            if old_style != style:
                self.fail(loc, f"fix {fid} replaces the {old_style} fix of line {old_loc.line} with a "
                               f"different style {style}", fid)
            self.forget_fix(fid)
        name = _FIX_HANDLERS.get(style)
        if name is None:
            name = next((h for prefix, h in _FIX_PREFIX_HANDLERS if style.startswith(prefix)), None)
        self.fixes[fid] = (style, loc)
        if name is None:
            if "bond" in style:
                self.find(loc, "unsupported", f"fix {style}: bonded particles; demdt checks contacts "
                                              "of unbonded spheres only")
            if style in INERT_FIX_STYLES or style.startswith(INERT_FIX_PREFIXES):
                self.skip_inert(f"fix {style}")
            else:
                self.skip_unknown(loc, f"fix {style}")
            return
        getattr(self, name)(fid, group, style, args[3:], loc)

    def forget_fix(self, fid: str):
        self.fixes.pop(fid, None)
        for name in [n for n, p in self.properties.items() if p.fix_id == fid]:
            del self.properties[name]
        self.templates.pop(fid, None)
        self.distributions.pop(fid, None)
        self.meshes.pop(fid, None)
        self.walls = [w for w in self.walls if w.fix_id != fid]
        self.inserters.pop(fid, None)
        self.frozen = [f for f in self.frozen if f[0] != fid]
        if self.timestep_check is not None and self.check_fix == fid:
            self.timestep_check = None
        self.integrators = [f for f in self.integrators if f[0] != fid]

    def cmd_unfix(self, args, loc):
        if len(args) != 1:
            self.fail(loc, "usage: unfix ID")
        if args[0] not in self.fixes:
            self.fail(loc, f"unfix: no fix with ID {args[0]!r}", args[0])
        self.forget_fix(args[0])

    def fix_property_global(self, fid, group, style, args, loc):
        usage = "fix ID group property/global name scalar|vector|peratomtype|matrix|peratomtypepair [ncols] values ..."
        self.need(args, 3, loc, usage)
        name, pstyle = args[0], args[1]
        styles = ("scalar", "vector", "peratomtype", "atomtype", "matrix", "peratomtypepair", "atomtypepair")
        if pstyle not in styles:
            self.fail(loc, f"property/global {name}: unknown style {pstyle!r}; valid styles are "
                           + ", ".join(styles), pstyle)
        is_matrix = pstyle in ("matrix", "peratomtypepair", "atomtypepair")
        ncols = 1
        vals_txt = args[2:]
        if is_matrix:
            ncols = self.integer(args[2], loc, f"property/global {name}: number of columns", low=1)
            vals_txt = args[3:]
        if not vals_txt:
            self.fail(loc, f"property/global {name}: no values given")
        values = [self.real(v, loc, f"property/global {name}: value {k + 1}") for k, v in enumerate(vals_txt)]
        if is_matrix:
            if len(values) % ncols:
                self.fail(loc, f"property/global {name}: {len(values)} values are not a multiple of "
                               f"the {ncols} columns")
            if pstyle != "matrix":
                nrows = len(values) // ncols
                if nrows != ncols:
                    self.fail(loc, f"property/global {name}: a peratomtypepair matrix for N types needs "
                                   f"N*N values; got {len(values)} values for N={ncols}")
                for a in range(ncols):
                    for b in range(a + 1, ncols):
                        if values[a * ncols + b] != values[b * ncols + a]:
                            self.fail(loc, f"property/global {name}: the matrix must be symmetric; "
                                           f"entry ({a + 1},{b + 1}) = {values[a * ncols + b]:g} but "
                                           f"({b + 1},{a + 1}) = {values[b * ncols + a]:g}")
        if pstyle == "scalar" and len(values) != 1:
            self.fail(loc, f"property/global {name}: a scalar takes one value, got {len(values)}")
        other = self.properties.get(name)
        if other is not None and other.fix_id != fid:
            self.fail(loc, f"property/global {name} is already defined by fix {other.fix_id} at "
                           f"{other.loc} (LIGGGHTS allows one; unfix it first)", name)
        wanted = {"youngsModulus": "per-type", "poissonsRatio": "per-type",
                  "coefficientRestitution": "pair", "coefficientFriction": "pair", "characteristicVelocity": "scalar",
                  "kn": "pair", "gamman": "pair", "gamman_abs": "pair"}     # the last three: hooke/stiffness
        kind = wanted.get(name)
        if kind is None and name in INERT_PROPERTIES:
            self.skip_inert(f"fix property/global {name}")
        elif kind is None:
            self.skip(loc, f"fix property/global {name}", "a property demdt does not use")
        elif kind == "per-type" and pstyle not in ("peratomtype", "atomtype", "vector"):
            self.fail(loc, f"property/global {name} must be given 'peratomtype', not {pstyle!r}", pstyle)
        elif kind == "pair" and pstyle not in ("peratomtypepair", "atomtypepair", "matrix"):
            self.fail(loc, f"property/global {name} must be given 'peratomtypepair', not {pstyle!r}", pstyle)
        elif kind == "pair" and pstyle == "matrix" and len(values) != ncols * ncols:
            self.fail(loc, f"property/global {name}: needs N*N values for N types")
        elif kind == "scalar" and pstyle != "scalar":
            self.fail(loc, f"property/global {name} must be given 'scalar', not {pstyle!r}", pstyle)
        self.properties[name] = Property(fid, name, pstyle, values, ncols, loc)

    def fix_particletemplate_sphere(self, fid, group, style, args, loc):
        self.need(args, 1, loc, "fix ID group particletemplate/sphere seed atom_type T density constant rho "
                                "radius constant r")
        self.seed(args[0], loc, "particletemplate/sphere: seed")
        atom_type = 1
        radius = density = None
        notes: list[str] = []
        i = 1
        while i < len(args):
            kw = args[i]
            if kw in ("atom_type", "volume_limit", "relative", "region", "region_variable",
                      "additional_group"):
                if i + 1 >= len(args):
                    self.fail(loc, f"particletemplate/sphere: '{kw}' needs a value", kw)
                val = args[i + 1]
                if kw == "atom_type":
                    atom_type = self.atom_type(val, loc, "particletemplate/sphere: atom_type")
                elif kw == "volume_limit":
                    self.real(val, loc, "particletemplate/sphere: volume_limit", low=0.0)
                elif kw == "relative":
                    if val not in ("yes", "no"):
                        self.fail(loc, f"particletemplate/sphere: relative must be yes or no, got {val!r}", val)
                    if val == "yes":
                        self.fail(loc, "particletemplate/sphere: 'relative yes' (radii in % of a "
                                       "reference radius) is not supported", val)
                elif kw == "region" and val not in self.regions:
                    self.fail(loc, f"particletemplate/sphere: region {val!r} is not defined", val)
                i += 2
            elif kw in ("radius", "density"):
                value, i, text = self.random_style(args, i, loc, kw)
                if kw == "radius":
                    radius = value
                else:
                    density = value
                if text:
                    notes.append(text)
            else:
                self.fail(loc, f"particletemplate/sphere: unknown keyword {kw!r}", kw)
        if density is None:
            self.fail(loc, "particletemplate/sphere: 'density' is required")
        if radius is None:
            self.fail(loc, "particletemplate/sphere: 'radius' is required")
        self.templates[fid] = Template(atom_type, radius, density, loc, "; ".join(notes))

    def random_style(self, args, i, loc, kw) -> tuple[float, int, str]:
        """'constant v' | 'uniform [number|mass] lo hi' | 'gaussian [number] mu sigma' |
        'lognormal [number] mu sigma' -> (the smallest value, next index, size note).

        LIGGGHTS truncates its distributions (src/probability_distribution.h): gaussian at
        mu +- 3 sigma (and refuses mu - 3 sigma < 0), lognormal at exp(mu +- 3 sigma).
        """
        what = f"particletemplate/sphere: {kw}"
        if i + 1 >= len(args):
            self.fail(loc, f"{what} needs a distribution and value(s)")
        dist = args[i + 1]
        j = i + 2
        if dist == "constant":
            if j >= len(args):
                self.fail(loc, f"{what} constant needs a value")
            return self.real(args[j], loc, what, low=0.0), j + 1, ""
        if dist not in ("uniform", "gaussian", "lognormal"):
            self.fail(loc, f"{what}: unknown distribution {dist!r}; expected constant, uniform, gaussian "
                           "or lognormal", dist)
        if j < len(args) and args[j] in ("number", "mass"):
            j += 1
        if j + 1 >= len(args):
            self.fail(loc, f"{what} {dist} needs two values")
        self.find(loc, "liggghts-refuses", f"{kw} {dist}: LIGGGHTS 3.8 accepts only '{kw} constant' "
                                           "(this is the 2.x-3.6 form)")
        if dist == "lognormal":
            mu = self.real(args[j], loc, f"{what} lognormal mu")
            sigma = self.real(args[j + 1], loc, f"{what} lognormal sigma", low=0.0, low_open=False)
            low = math.exp(mu - 3.0 * sigma)
            text = (f"{kw} lognormal mu={mu:g} sigma={sigma:g}: the smallest, exp(mu - 3 sigma) = "
                    f"{low:g}, is checked (LIGGGHTS truncates there)")
            return low, j + 2, text
        a = self.real(args[j], loc, f"{what} {dist}", low=0.0)
        b = self.real(args[j + 1], loc, f"{what} {dist}", low=0.0, low_open=False)
        if dist == "uniform":
            if b < a:
                self.fail(loc, f"{what} uniform: the upper bound {b:g} is below the lower {a:g}")
            text = f"{kw} uniform {a:g}..{b:g}: the smallest, {a:g}, is checked"
            return a, j + 2, text
        low = a - 3.0 * b
        if low <= 0.0:
            self.fail(loc, f"{what} gaussian mu={a:g} sigma={b:g}: mu - 3 sigma = {low:g} <= 0; LIGGGHTS "
                           "refuses it ('please increase mu or decrease sigma')")
        text = (f"{kw} gaussian mu={a:g} sigma={b:g}: the smallest, mu - 3 sigma = {low:g}, is checked "
                "(LIGGGHTS truncates there)")
        return low, j + 2, text

    def fix_particletemplate_other(self, fid, group, style, args, loc):
        self.find(loc, "unsupported", f"fix {style}: non-spherical particle templates; demdt checks "
                                      "spheres only")

    def fix_particledistribution(self, fid, group, style, args, loc):
        usage = f"fix ID group {style} seed ntemplates template1 weight1 ..."
        if style not in ("particledistribution/discrete", "particledistribution/discrete/massbased",
                         "particledistribution/discrete/numberbased"):
            self.skip(loc, f"fix {style}")
            return
        self.need(args, 2, loc, usage)
        self.seed(args[0], loc, f"{style}: seed")
        n = self.integer(args[1], loc, f"{style}: number of templates", low=1)
        pairs = args[2:]
        if len(pairs) != 2 * n:
            self.fail(loc, f"{style}: {n} template(s) need {2 * n} words (template weight ...), "
                           f"got {len(pairs)}")
        entries = []
        total = 0.0
        for k in range(n):
            tid, w = pairs[2 * k], pairs[2 * k + 1]
            if tid not in self.templates:
                if tid in self.fixes:
                    self.fail(loc, f"{style}: fix {tid} is a {self.fixes[tid][0]}, not a "
                                   "particletemplate/sphere; demdt checks spheres only", tid)
                self.fail(loc, f"{style}: particle template {tid!r} is not defined", tid)
            weight = self.real(w, loc, f"{style}: weight of {tid}", low=0.0)
            total += weight
            entries.append((tid, weight))
        if abs(total - 1.0) > 1e-6:
            self.note(loc, f"{style}: weights add up to {total:g}; LIGGGHTS normalises them")
        self.distributions[fid] = (entries, loc)

    def fix_mesh_surface(self, fid, group, style, args, loc):
        mesh_file = None
        atom_type = None
        i = 0
        while i < len(args):
            kw = args[i]
            if kw in ("file", "type"):
                if i + 1 >= len(args):
                    self.fail(loc, f"{style}: '{kw}' needs a value", kw)
                if kw == "file":
                    mesh_file = args[i + 1]
                else:
                    atom_type = self.atom_type(args[i + 1], loc, f"{style}: type")
                i += 2
            elif kw == "generate" or kw == "fix":
                if i + 1 >= len(args):
                    self.fail(loc, f"{style}: '{kw}' needs a value", kw)
                mesh_file = f"{kw} {args[i + 1]}"
                i += 2
            else:
                i += 1
        if mesh_file is None:
            self.fail(loc, f"{style}: 'file mesh.stl' is required")
        if atom_type is None:
            atom_type = 1
            self.note(loc, f"fix {fid} {style}: no 'type' given; LIGGGHTS uses material type 1")
        self.meshes[fid] = (atom_type, mesh_file, loc)

    def fix_wall_gran(self, fid, group, style, args, loc):
        usage = (f"fix ID group {style} model hertz tangential history primitive type T zplane z | "
                 "mesh n_meshes N meshes ID1 ...")
        old_model = None
        if style != "wall/gran":
            rest = style[len("wall/gran"):].lstrip("/")
            old_model = OLD_PAIR_STYLES.get("gran/" + rest)
            if old_model is None:
                if "stiffness" in rest:
                    self.fail(loc, f"fix {style} is the LIGGGHTS 1.x-2.x form, which LIGGGHTS 3.8 does not "
                                   "know; write 'fix ID group wall/gran model hooke/stiffness ...'", style)
                self.fail(loc, f"unknown wall style 'fix {style}'", style)
            self.find(loc, "liggghts-refuses", f"fix {style} is the LIGGGHTS 1.x-2.x form; LIGGGHTS 3.8 "
                                               "knows only 'fix wall/gran model ...'")
            args = list(args)
            while args and INT_RE.match(args[0]):
                args.pop(0)
        models, i = self.gran_models(args, 0, loc, f"fix {style}")
        if old_model is not None:
            models.setdefault("model", old_model)
        if i >= len(args):
            self.fail(loc, f"fix {style}: missing wall style 'primitive' or 'mesh'; usage: {usage}")
        walls: list[tuple[int, str, Location]] = []
        kind = args[i]
        if kind == "primitive" or (kind == "type" and old_model is not None):
            if kind == "primitive":
                i += 1
            if i + 1 >= len(args) or args[i] != "type":
                self.fail(loc, f"fix {style}: 'primitive' must be followed by 'type T'; usage: {usage}")
            t = self.atom_type(args[i + 1], loc, f"fix {style}: wall type")
            i += 2
            if i >= len(args) or args[i] not in PRIMITIVES:
                got = args[i] if i < len(args) else "end of line"
                self.fail(loc, f"fix {style}: expected a primitive ({', '.join(PRIMITIVES)}), got {got!r}")
            prim = args[i]
            nargs = PRIMITIVES[prim]
            if len(args) - i - 1 < nargs:
                self.fail(loc, f"fix {style}: {prim} needs {nargs} value(s)")
            for k in range(nargs):
                self.real(args[i + 1 + k], loc, f"fix {style}: {prim} value {k + 1}")
            if prim.endswith("cylinder"):
                self.real(args[i + 1], loc, f"fix {style}: {prim} radius", low=0.0)
            i += 1 + nargs
            walls.append((t, prim, loc))
        elif kind == "mesh":
            if i + 2 >= len(args) or args[i + 1] != "n_meshes":
                self.fail(loc, f"fix {style}: 'mesh' must be followed by 'n_meshes N meshes ID ...'")
            n = self.integer(args[i + 2], loc, f"fix {style}: n_meshes", low=1)
            if i + 3 >= len(args) or args[i + 3] != "meshes":
                self.fail(loc, f"fix {style}: 'n_meshes {n}' must be followed by 'meshes ID ...'")
            ids = args[i + 4:i + 4 + n]
            if len(ids) != n:
                self.fail(loc, f"fix {style}: n_meshes {n} but {len(ids)} mesh ID(s) follow")
            for mid in ids:
                if mid not in self.meshes:
                    self.fail(loc, f"fix {style}: {mid!r} is not a fix mesh/surface", mid)
                t, mfile, mloc = self.meshes[mid]
                walls.append((t, f"mesh:{Path(mfile).name}", mloc))
            i += 4 + n
        else:
            self.fail(loc, f"fix {style}: expected 'primitive' or 'mesh', got {kind!r}; usage: {usage}", kind)
        # general keywords, then model keywords
        rest = args[i:]
        kws: dict[str, str] = {}
        j = 0
        while j < len(rest):
            key = rest[j]
            if is_real(key):
                self.fail(loc, f"fix {style}: expected a keyword, got the number {key!r}", key)
            nval = 2 if key == "shear" else 1
            if key == "contact_area" and j + 1 < len(rest) and rest[j + 1] == "constant":
                nval = 2
            if len(rest) - j - 1 < nval:
                self.fail(loc, f"fix {style}: keyword {key!r} needs {nval} value(s)", key)
            if key == "shear":
                if rest[j + 1] not in ("x", "y", "z"):
                    self.fail(loc, f"fix {style}: shear direction must be x, y or z", rest[j + 1])
                self.real(rest[j + 2], loc, f"fix {style}: shear velocity")
            kws[key] = rest[j + 1]
            j += 1 + nval
        # each wall has its own contact model instance: its own law and its own limitForce
        # (off unless given), src/fix_wall_gran.cpp; no model named: the pair style's
        law = self.model_law(models["model"], loc) if "model" in models else None
        limit = self.limit_force(kws, loc)
        damping = self.stiffness_damping(models.get("model", ""), kws, loc)
        self.gran_model_notes(models, kws, loc, f"fix {style}")
        for t, k, wl in walls:
            self.walls.append(Wall(t, k, wl, fid, law, limit, damping, models.get("tangential"),
                                   *self.tangential_switches(kws, loc)))
        if "shear" in kws:
            v = abs(self.real(rest[rest.index("shear") + 2], loc, "shear velocity")) * self.factor("velocity")
            self.find(loc, "speed", f"fix {fid}: the wall moves (shear) at {v:g} m/s", v)

    def fix_check_timestep_gran(self, fid, group, style, args, loc):
        usage = "fix ID group check/timestep/gran nevery fraction_r fraction_h [warn yes|no] [error yes|no] [vmax v]"
        args = list(args)
        if args and args[0] == "check_every_time":
            args.pop(0)
        self.need(args, 3, loc, usage)
        self.integer(args[0], loc, "check/timestep/gran: nevery", low=1)
        fr = self.real(args[1], loc, "check/timestep/gran: fraction_r", low=0.0)
        fh = self.real(args[2], loc, "check/timestep/gran: fraction_h", low=0.0)
        vmax = 0.0
        rest = args[3:]
        if len(rest) % 2:
            self.fail(loc, f"check/timestep/gran: keyword {rest[-1]!r} needs a value", rest[-1])
        for k in range(0, len(rest), 2):
            key, val = rest[k], rest[k + 1]
            if key in ("warn", "error"):
                if val not in ("yes", "no"):
                    self.fail(loc, f"check/timestep/gran: {key} must be yes or no, got {val!r}", val)
            elif key == "vmax":
                vmax = self.real(val, loc, "check/timestep/gran: vmax", low=0.0, low_open=False)
            else:
                self.fail(loc, f"check/timestep/gran: unknown keyword {key!r}", key)
        self.timestep_check = TimestepCheck(fr, fh, vmax, loc)
        self.check_fix = fid

    def fix_integrator(self, fid, group, style, args, loc):
        if style != "nve/sphere":
            self.note(loc, f"fix {style}: demdt assumes velocity Verlet (nve/sphere) for it")
        self.integrators.append((fid, group, loc))
        self.any_integrator = True

    def fix_freeze(self, fid, group, style, args, loc):
        self.frozen.append((fid, group, loc))

    def fix_dt_reset(self, fid, group, style, args, loc):
        self.skip(loc, f"fix {style}", "it changes the step during the run; demdt checks the "
                                       "'timestep' value, give the largest step it may choose there")

    # -- insertion, resizing, moving meshes ------------------------------------------------
    def fix_insert(self, fid, group, style, args, loc):
        if style in ("insert/pack/face", "insert/pack/face/universe"):
            self.find(loc, "unsupported", f"fix {style}: particles from a resolved CFD-DEM face "
                                          "(sizes come from the coupling); demdt cannot read them")
            return
        dists = []
        i = 0
        while i < len(args):
            kw = args[i]
            if kw == "distributiontemplate" and i + 1 < len(args):
                did = args[i + 1]
                if did not in self.distributions:
                    self.fail(loc, f"fix {style}: distributiontemplate {did!r} is not a fix "
                                   "particledistribution/discrete", did)
                dists.append(did)
                i += 2
            elif kw == "seed" and i + 1 < len(args):
                self.seed(args[i + 1], loc, f"fix {style}: seed")
                i += 2
            elif kw == "vel" and i + 1 < len(args):
                i = self.insert_velocity(args, i + 1, loc, f"fix {fid} {style}")
            else:
                i += 1
        if not dists:
            self.fail(loc, f"fix {style}: 'distributiontemplate ID' is required")
        self.inserters[fid] = Inserter(style, group, dists, [], loc)
        self.any_inserter = True

    def insert_velocity(self, args, i, loc, what) -> int:
        """``vel constant vx vy vz`` | ``vel uniform vx dvx vy dvy vz dvz``: a speed finding."""
        form = args[i]
        n = {"constant": 3, "uniform": 6, "gaussian": 6}.get(form)
        if n is None or len(args) - i - 1 < n or not all(is_real(a) for a in args[i + 1:i + 1 + n]):
            self.note(loc, f"{what}: velocity '{' '.join(args[i:i + 4])}' not read")
            return i + 1
        vals = [float(a) for a in args[i + 1:i + 1 + n]]
        if form == "constant":
            comps = vals
        else:   # mean and spread per axis: the largest magnitude it can reach
            comps = [abs(vals[k]) + (abs(vals[k + 1]) if form == "uniform" else 3.0 * abs(vals[k + 1]))
                     for k in (0, 2, 4)]
        v = math.sqrt(sum(c * c for c in comps)) * self.factor("velocity")
        self.find(loc, "speed", f"{what}: particles inserted at up to {v:g} m/s", v)
        return i + 1 + n

    def fix_pour(self, fid, group, style, args, loc):
        """LAMMPS/LIGGGHTS 1.x-2.x ``fix pour N type seed [diam lo hi | diam one D | diam range lo
        hi | diam poly N d p ...] [dens lo hi] [vel ...]``: the smallest diameter and density."""
        self.need(args, 3, loc, "fix ID group pour N type seed keyword values ...")
        self.integer(args[0], loc, "fix pour: N", low=0)
        t = self.atom_type(args[1], loc, "fix pour: type")
        self.seed(args[2], loc, "fix pour: seed")
        diam_lo, dens_lo = 1.0, 1.0
        i = 3
        while i < len(args):
            kw = args[i]
            if kw == "diam":
                if i + 1 < len(args) and args[i + 1] == "one":
                    self.need(args, i + 3, loc, "diam one D")
                    diam_lo, i = self.real(args[i + 2], loc, "fix pour: diam", low=0.0), i + 3
                elif i + 1 < len(args) and args[i + 1] == "range":
                    self.need(args, i + 4, loc, "diam range lo hi")
                    diam_lo, i = self.real(args[i + 2], loc, "fix pour: diam lo", low=0.0), i + 4
                elif i + 1 < len(args) and args[i + 1] == "poly":
                    self.need(args, i + 3, loc, "diam poly N d1 p1 ...")
                    n = self.integer(args[i + 2], loc, "fix pour: diam poly N", low=1)
                    self.need(args, i + 3 + 2 * n, loc, "diam poly N d1 p1 ...")
                    diam_lo = min(self.real(args[i + 3 + 2 * k], loc, "fix pour: diam", low=0.0)
                                  for k in range(n))
                    i += 3 + 2 * n
                else:
                    self.need(args, i + 3, loc, "diam lo hi")
                    diam_lo, i = self.real(args[i + 1], loc, "fix pour: diam lo", low=0.0), i + 3
            elif kw == "dens":
                self.need(args, i + 3, loc, "dens lo hi")
                dens_lo, i = self.real(args[i + 1], loc, "fix pour: dens lo", low=0.0), i + 3
            elif kw == "vel":
                vals = [a for a in args[i + 1:i + 6] if is_real(a)]
                if vals:
                    v = max(abs(float(a)) for a in vals) * self.factor("velocity")
                    self.find(loc, "speed", f"fix {fid} pour: velocity component up to {v:g} m/s", v)
                i += 1 + len(vals)
            else:
                i += 1
        self.find(loc, "liggghts-refuses", "fix pour is the LIGGGHTS 1.x-2.x insertion; LIGGGHTS 3.8 "
                                           "has no fix pour (use fix insert/*)")
        self.note(loc, f"fix {fid} pour: the smallest particles (diameter {diam_lo:g}, density "
                       f"{dens_lo:g}) are checked")
        entry = (t, diam_lo / 2.0, dens_lo, loc, "pour", "fix pour: the smallest diameter and density", group)
        self.inserters[fid] = Inserter(style, group, [], [entry], loc)
        self.any_inserter = True

    def fix_resize(self, fid, group, style, args, loc):
        self.find(loc, "unsupported", f"fix {style} changes particle diameters during the run; demdt "
                                      "does not follow them")

    def fix_adapt(self, fid, group, style, args, loc):
        if "diameter" in args or any(a.startswith("diameter") for a in args):
            self.fix_resize(fid, group, "adapt ... diameter", args, loc)
        elif any(a in ("pair", "property/global") for a in args):
            self.find(loc, "unsupported", f"fix {style} changes contact properties during the run; "
                                          "demdt does not follow them")
        else:
            self.skip(loc, f"fix {style}")

    def fix_move_mesh(self, fid, group, style, args, loc):
        V = self.factor("velocity")
        for k, word in enumerate(args):
            vals = args[k + 1:k + 4]
            if word == "linear" and len(vals) == 3 and all(is_real(a) for a in vals):
                v = math.sqrt(sum(float(a) ** 2 for a in vals)) * V
                self.find(loc, "speed", f"fix {fid} move/mesh: the mesh moves at {v:g} m/s", v)
            elif word == "wiggle" and k + 6 < len(args) and args[k + 1] == "amplitude":
                amp = args[k + 2:k + 5]
                if args[k + 5] == "period" and all(is_real(a) for a in amp + [args[k + 6]]) \
                        and float(args[k + 6]) > 0:
                    a = math.sqrt(sum(float(x) ** 2 for x in amp)) * self.factor("length")
                    v = 2.0 * math.pi * a / float(args[k + 6])
                    self.find(loc, "speed", f"fix {fid} move/mesh: wiggle up to {v:g} m/s", v)
            elif word in ("rotate", "riggle"):
                self.note(loc, f"fix {fid} move/mesh {word}: the mesh speed depends on the distance "
                               "from the axis; give it with --velocity")


_FIX_HANDLERS = {
    "property/global": "fix_property_global",
    "particletemplate/sphere": "fix_particletemplate_sphere",
    "particletemplate/multisphere": "fix_particletemplate_other",
    "particletemplate/multiplespheres": "fix_particletemplate_other",
    "particletemplate/superquadric": "fix_particletemplate_other",
    "check/timestep/gran": "fix_check_timestep_gran",
    "dt/reset": "fix_dt_reset",
    "freeze": "fix_freeze",
    "pour": "fix_pour",
    "scale/diameter": "fix_resize",
    "adapt": "fix_adapt",
    "move/mesh": "fix_move_mesh",
}
_FIX_PREFIX_HANDLERS = (
    ("wall/gran", "fix_wall_gran"),
    ("mesh/surface", "fix_mesh_surface"),
    ("particledistribution/discrete", "fix_particledistribution"),
    ("insert/", "fix_insert"),
    ("nve", "fix_integrator"),
)
