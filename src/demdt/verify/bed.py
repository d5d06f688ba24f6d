"""The packed-bed case of `demdt verify` (issue 10, section 1, case 3): settle under gravity, then compress.

What a DEM engineer checks in a packed bed (a column, a silo at rest, a compacted powder before a
press or a triaxial sample) is that it stays put: the run is stable (no bead lost, no energy
growing out of nothing) and its structure is right, the packing fraction phi of the bulk (random
loose packing of frictional spheres ~0.55-0.60, random close 0.64; Scott & Kilgour 1969, Onoda &
Liniger 1990) and the mean coordination number Z (~4-6 for frictional spheres: Silbert, Ertas, Grest,
Halsey & Levine, Phys. Rev. E 65 (2002) 031304). A time step that is too long for the packing's
stiffest body shows here first: energy appears in an enduring contact network (docs/packing.md).

Set-up (SI; written from the LIGGGHTS 3.8 manual):

* a square box of side ``box_width`` (primitive xplane/yplane walls) on a floor (primitive zplane at
  z = 0); deterministic filling (:func:`demdt.verify.granular.lattice_fill`: the lowest points of a cubic
  lattice of spacing 2.2 r, jittered by at most 0.02 r from ``numpy.random.default_rng(seed)``);
* the beads settle under gravity for ``settle_time``; then a plate (an ASCII STL square a little
  smaller than the box, placed one radius above the highest bead's top: ``bound(all,zmax)`` + 2 r)
  comes down as a servo wall
  (``fix mesh/surface/stress/servo``, ``ctrlPV force``) to the target force ``pressure`` x box area,
  speed capped at ``plate_speed``, and holds it for the rest of the run;
* ``pair_style gran model hertz tangential history``, ``fix nve/sphere``; thermo every sample
  interval: step, atoms, translational and rotational KE, the plate's height and its force;
  at the end, a dump of the atoms (id x y z radius mass, 12 digits) and of the contacts
  (``compute pair/gran/local id delta``, read by :func:`demdt.verify.packing.read_liggghts_dump`).

Observables (final values of the run): ``packing_fraction`` (:func:`packing_fraction` of the core:
one bead diameter in from each side wall, 2 d above the floor and 2 d below the plate),
``coordination`` (mean contacts per bead from the contact dump, bead-bead only, over the beads
whose centres are in the core), ``plate_height`` (m) and ``ke_rot`` (J, the held bed's residual
rotational energy over the last 20 % of the run); series: the kinetic energies (J), the plate's
height and force. Status: ``ok``, ``lost-atoms``, ``unstable`` (non-finite values, a kinetic
energy above 10 x M g H after settling: more than the whole bed falling its own height ten times, or
the plate's mesh thrown out of the box, which LIGGGHTS reports as an error), ``failed``, ``timed-out``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from demdt.errors import DemdtInputError, check_array, check_real
from demdt.model.contactset import ContactSet
from demdt.model.materials import Material
from demdt.verify.case import CaseRun
from demdt.verify.cases import register
from demdt.verify.granular import (GRAVITY, check_bead_fields, default_glass, lattice_fill,
                                   bead_box_lines, bead_lines, run_case_script, script_steps, thermo_columns,
                                   triangle_mesh)

BLOW_UP_FACTOR = 10.0
RESIDUAL_WINDOW = 0.8
"""ke_rot is the mean over the samples after this fraction of the run."""
PACKING_FRACTION_GUESS = 0.6
"""The packing fraction that turns the plate's stress into a bed depth for the packing cap."""
MESH_FILE = "plate.stl"
LOG_FILE = "bed.log"
ATOM_DUMP = "atoms.dump"
PAIR_DUMP = "pairs.dump"
PAIR_KEYWORDS = ("id", "delta")
SETTLE_HEADER = ("Step", "Atoms", "KinEng", "rke")
PRESS_HEADER = SETTLE_HEADER + ("plate[9]", "plate[3]")
"""thermo: step, atoms, KE, rotational KE, then (pressing) the servo mesh's z position (f_plate[9]) and
force along z (f_plate[3])."""


def packing_fraction(spheres, region, *, points: int = 24) -> float:
    """Volume fraction of spheres (n, 4: x, y, z, radius, m) inside a box region ((x0, x1), (y0, y1),
    (z0, z1)), m: a sphere wholly inside counts 4/3 pi r^3, one wholly outside 0, and a sphere cut by
    the box's faces its volume times the share of the points of a midpoint grid of ``points``^3 over
    its bounding cube in the sphere that are also in the box. The tests check it on simple
    cubic (pi/6) and FCC (pi/(3 sqrt 2)) lattices within 0.3 %."""
    s = np.asarray(check_array("spheres", spheres), dtype=float)
    if s.ndim != 2 or s.shape[1] != 4:
        raise DemdtInputError("spheres", f"shape {s.shape}", "expected an (n, 4) array of x, y, z, radius")
    lo = np.array([float(a) for a, _ in region])
    hi = np.array([float(b) for _, b in region])
    if lo.shape != (3,) or not np.all(hi > lo):
        raise DemdtInputError("region", region, "expected ((x0, x1), (y0, y1), (z0, z1)) with x0 < x1 etc.")
    c, r = s[:, :3], s[:, 3]
    inside = np.all((c - r[:, None] >= lo) & (c + r[:, None] <= hi), axis=1)
    touches = np.all((c + r[:, None] > lo) & (c - r[:, None] < hi), axis=1) & ~inside
    volume = 4.0 / 3.0 * math.pi * float(np.sum(r[inside] ** 3))
    u = (np.arange(points) + 0.5) / points * 2.0 - 1.0           # midpoints on [-1, 1]
    gx, gy, gz = np.meshgrid(u, u, u, indexing="ij")
    in_ball = gx**2 + gy**2 + gz**2 <= 1.0
    n_ball = np.count_nonzero(in_ball)
    for (x, y, z), rad in zip(c[touches], r[touches]):
        px, py, pz = x + rad * gx, y + rad * gy, z + rad * gz
        in_box = (px >= lo[0]) & (px <= hi[0]) & (py >= lo[1]) & (py <= hi[1]) & (pz >= lo[2]) & (pz <= hi[2])
        volume += 4.0 / 3.0 * math.pi * rad**3 * np.count_nonzero(in_ball & in_box) / n_ball
    return volume / float(np.prod(hi - lo))


@register
@dataclass(frozen=True)
class BedCase:
    """A bed of equal beads in a square box, settled under gravity, then pressed by a servo plate (SI).

    material : beads and walls (default: :func:`demdt.verify.granular.default_glass`); bead_radius r, m;
    n_beads >= 2; box_width m (>= 8 r); settle_time s (before the plate moves); pressure Pa (the
    plate's target stress, > 0); plate_speed m/s (the servo's speed cap); seed (integer >= 0);
    packing_cap : the ladder's recommendation is capped at the packing's limit (:meth:`law_options`).
    """

    name: ClassVar[str] = "bed"
    description: ClassVar[str] = "a packed bed of glass beads settled, then pressed by a servo plate: stability, packing fraction"
    observables: ClassVar[dict[str, str]] = {
        "packing_fraction": "final volume fraction of the bed's core, dimensionless",
        "coordination": "final mean bead-bead contacts per bead in the core",
        "plate_height": "final height of the pressing plate, m",
        "ke_rot": "rotational kinetic energy of the held bed, mean over the last 20 % of the run, J (shown, "
                  "not judged: it decays where the step is stable for the packing)",
    }
    """All are one number per run (``scalars``); packing_fraction and coordination with a spatial standard
    error, so the verdict rests on them. ke_rot has none: the residual energy of a stable held bed
    spans orders of magnitude between runs (slip events decaying), so only its size is telling: a
    frictional jitter at a step above the packing's limit keeps it ~1000 x up."""

    material: Material = field(default_factory=default_glass)
    bead_radius: float = 0.003
    n_beads: int = 500
    box_width: float = 0.048
    settle_time: float = 0.25
    pressure: float = 2e4
    plate_speed: float = 0.1
    seed: int = 7
    packing_cap: bool = False

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)
        check_bead_fields(self, 2)
        set_("pressure", check_real("pressure", self.pressure, low=0.0))
        set_("plate_speed", check_real("plate_speed", self.plate_speed, low=0.0))
        if not isinstance(self.packing_cap, bool):
            raise DemdtInputError("packing_cap", self.packing_cap, "expected True or False")

    @property
    def bead_mass(self) -> float:
        return self.material.sphere_mass(self.bead_radius)

    def initial_positions(self) -> np.ndarray:
        return lattice_fill(self.n_beads, self.bead_radius, self.box_width, self.seed)

    @property
    def lattice_top(self) -> float:
        return float(self.initial_positions()[:, 2].max()) + 2 * self.bead_radius

    def contacts(self) -> ContactSet:
        return ContactSet.of_sizes(self.material, [self.bead_radius], self.material, wall=True)

    def law_options(self) -> dict:
        """recommend's extra keywords for the ladder: with ``packing_cap``, the packing cap
        (:mod:`demdt.advisor.packing`) with the plate's stress as a bed depth, H = p / (phi rho g) at
        phi = :data:`PACKING_FRACTION_GUESS`, and the default coordination; else none."""
        if not self.packing_cap:
            return {}
        return {"packing_depth": self.pressure / (PACKING_FRACTION_GUESS * self.material.density * GRAVITY)}

    def speed_range(self) -> tuple[float, float]:
        """(plate_speed, sqrt(2 g H)) m/s: the plate's speed cap (the pressing's contact speeds) up to a
        bead falling the whole initial lattice height H (the hardest impact of the settling)."""
        return min(self.plate_speed, math.sqrt(2 * GRAVITY * self.lattice_top)), math.sqrt(2 * GRAVITY * self.lattice_top)

    def default_time(self, quick: bool) -> float:
        """Pressing and holding after the settling, s: 0.25 (quick) or 0.6."""
        return 0.25 if quick else 0.6

    def mesh(self):
        """The plate: a square of side box_width - r at z = 0 (the script moves it above the settled bed), normal -z."""
        a = (self.box_width - self.bead_radius) / 2
        c = [(-a, -a, 0.0), (a, -a, 0.0), (a, a, 0.0), (-a, a, 0.0)]
        return triangle_mesh([(c[0], c[2], c[1]), (c[0], c[3], c[2])])

    def script(self, time_step: float, simulated_time: float, sample_interval: float, *, dumps: bool = True) -> str:
        """A complete LIGGGHTS 3.8 input: settle ``settle_time``, then press and hold ``simulated_time``."""
        dt, settle, steps, every = script_steps(time_step, simulated_time, sample_interval, self.settle_time)
        r, w, m = self.bead_radius, self.box_width, self.material
        top = self.lattice_top
        force = self.pressure * w * w
        lines = bead_box_lines(LOG_FILE, m, r, w, -2 * r, top + 2 * r, dt)
        walls = (("xplane", -w / 2), ("xplane", w / 2), ("yplane", -w / 2), ("yplane", w / 2), ("zplane", 0.0))
        for k, (axis, pos) in enumerate(walls):
            lines.append(f"fix wall{k} all wall/gran model hertz tangential history primitive type 2 {axis} {pos:.12g}")
        lines += bead_lines(self.initial_positions(), r, m.density)
        lines += ["compute pgl all pair/gran/local " + " ".join(PAIR_KEYWORDS),
                  "thermo_style custom step atoms ke c_rke", "thermo_modify lost ignore norm no", f"thermo {every}",
                  f"run {settle}",
                  # the plate starts one radius above the highest bead of the settled bed
                  f"variable ztop equal bound(all,zmax)+{2 * r:.12g}",
                  f"fix plate all mesh/surface/stress/servo file {MESH_FILE} type 2 move 0 0 ${{ztop}} "
                  f"com 0 0 ${{ztop}} ctrlPV force axis 0 0 1 target_val {-force:.12g} "
                  f"vel_max {self.plate_speed:.12g} kp 5",
                  "fix platewall all wall/gran model hertz tangential history mesh n_meshes 1 meshes plate",
                  "thermo_style custom step atoms ke c_rke f_plate[9] f_plate[3]", "thermo_modify lost ignore norm no",
                  f"run {steps}"]
        if dumps:
            lines += dump_lines()
        return "\n".join(lines) + "\n"

    @property
    def n_particles(self) -> int:
        return self.n_beads

    def run(self, time_step: float, simulated_time: float, *, np: int = 1, timeout: float = 600.0) -> CaseRun:
        """Settle, press and hold for ``simulated_time`` s after the settling. time: s since the start;
        series: translational_ke, rotational_ke (J), plate_z (m, the plate's height, NaN while settling),
        plate_force (N, z); scalars: packing_fraction, coordination, plate_height, core_beads (scalar_stderr:
        see :meth:`structure`), ke_rot (J, the mean of rotational_ke over the last 20 %)."""
        return CaseRun(**self.simulate(time_step, simulated_time, processes=np, timeout=timeout)[0])

    def simulate(self, time_step, simulated_time, *, processes=1, timeout=600.0, sample_interval=None, engine=None):
        """(the fields of a CaseRun as a dict, the final :class:`~demdt.verify.packing.ContactNetwork` or
        None); ``sample_interval`` s (default (settle_time + simulated_time) / 400)."""
        from demdt.verify.packing import network_from_dump_text

        interval = (self.settle_time + simulated_time) / 400 if sample_interval is None else sample_interval
        text = self.script(time_step, simulated_time, interval)
        res = run_case_script(text, inputs={MESH_FILE: self.mesh().ascii_stl("plate")},
                              outputs=(LOG_FILE, ATOM_DUMP, PAIR_DUMP), timeout=timeout, np=processes, engine=engine,
                              prefix="demdt-bed-")
        total = round(self.settle_time / time_step) + round(simulated_time / time_step)
        out = dict(time_step=time_step, status=res.status, message=res.message, n_particles=self.n_beads,
                   wall_time_s=res.wall_time_s, time=np.zeros(0), series={}, scalars={})
        if res.status == "timed-out":
            return out, None
        log = res.files.get(LOG_FILE) or res.output
        settling = thermo_columns(log, SETTLE_HEADER)
        pressing = thermo_columns(log, PRESS_HEADER)
        data = np.vstack([np.column_stack([settling, np.full((len(settling), 2), np.nan)]), pressing])
        if len(data):
            _, keep = np.unique(data[:, 0], return_index=True)
            data = data[np.sort(keep)]
        out.update(time=data[:, 0] * time_step, series={"translational_ke": data[:, 2], "rotational_ke": data[:, 3],
                                                        "plate_z": data[:, 4], "plate_force": data[:, 5]})
        # what the thermo output shows comes first: a blown-up bed can make LIGGGHTS stop with an
        # unrelated error (the plate's mesh "left the domain", "Atom types must start from 1")
        after = f"; then LIGGGHTS stopped: {res.message}" if res.status == "failed" else ""
        if not (np.all(np.isfinite(data[:, :4])) and np.all(np.isfinite(pressing))):
            return {**out, "status": "unstable", "message": "a non-finite value in the thermo output" + after}, None
        lost = np.flatnonzero(data[:, 1] != self.n_beads)
        if lost.size:
            return {**out, "status": "lost-atoms", "message": f"{self.n_beads - int(data[lost[0], 1])} of "
                    f"{self.n_beads} beads lost by t = {data[lost[0], 0] * time_step:.4g} s" + after}, None
        ke = data[:, 2] + data[:, 3]
        late = data[:, 0] * time_step > 0.5 * self.settle_time
        limit = BLOW_UP_FACTOR * self.n_beads * self.bead_mass * GRAVITY * self.lattice_top
        if np.any(late) and ke[late].max() > limit:
            return {**out, "status": "unstable", "message": f"kinetic energy {ke[late].max():.3g} J above {limit:.3g} J "
                                                            "after the settling" + after}, None
        if res.status == "failed" and "left the domain" in res.message:
            # the beads threw the servo plate out of the box between two samples
            return {**out, "status": "unstable", "message": "the plate was pushed out of the box: " + res.message}, None
        if res.status != "ok":
            return out, None
        if not len(data) or data[-1, 0] != total:
            return {**out, "status": "failed", "message": f"the thermo output stops before step {total}"}, None
        net = network_from_dump_text(res.files[ATOM_DUMP], res.files[PAIR_DUMP], keywords=PAIR_KEYWORDS)
        out["scalars"], out["scalar_stderr"] = self.structure(net, float(data[-1, 4]))
        out["scalars"]["ke_rot"] = float(np.mean(data[int(RESIDUAL_WINDOW * len(data)):, 3]))
        return out, net

    def core(self, plate_height: float):
        """The core region ((x0, x1), (y0, y1), (z0, z1)), m: d in from the side walls, 2 d off floor and plate."""
        d, a = 2 * self.bead_radius, self.box_width / 2 - 2 * self.bead_radius
        return (-a, a), (-a, a), (2 * d, plate_height - 2 * d)

    def structure(self, network, plate_height: float) -> tuple[dict, dict]:
        """(scalars, their standard errors) of a final state: packing_fraction, coordination (of the core),
        plate_height, core_beads. The packing fraction's error is the spread of the core's eight octants,
        std / sqrt(8); the coordination's std / sqrt(n) over the core's beads (neighbours are correlated:
        a lower bound)."""
        region = self.core(plate_height)
        if region[2][1] <= region[2][0] + 2 * self.bead_radius:
            raise DemdtInputError("plate_height", plate_height, "the bed is too shallow for a core 2 d from floor and plate")
        spheres = np.column_stack([network.positions, network.radii])
        z = network.coordination() - _wall_contacts(network)
        p = network.positions
        core = np.all([(p[:, k] >= lo) & (p[:, k] <= hi) for k, (lo, hi) in enumerate(region)], axis=0)
        mids = [0.5 * (lo + hi) for lo, hi in region]
        octants = [packing_fraction(spheres, [(lo, m) if b == 0 else (m, hi) for (lo, hi), m, b in zip(region, mids, bits)])
                   for bits in np.ndindex(2, 2, 2)]
        values = {"packing_fraction": float(np.mean(octants)), "coordination": float(z[core].mean()),
                  "plate_height": plate_height, "core_beads": float(core.sum())}
        errors = {"packing_fraction": float(np.std(octants, ddof=1) / math.sqrt(8)),
                  "coordination": float(np.std(z[core], ddof=1) / math.sqrt(core.sum()))}
        return values, errors

    def with_walls(self, network, plate_height: float):
        """``network`` plus its bead-wall contacts with the five planes (sides, floor, plate at
        ``plate_height``): overlap r - distance, normal from the wall towards the bead. LIGGGHTS' pair
        dump holds bead-bead contacts only; these walls are planes, so their contacts follow exactly."""
        from demdt.verify.packing import ContactNetwork, WALL

        w, p, r = self.box_width, network.positions, network.radii
        planes = ((0, -w / 2, 1.0), (0, w / 2, -1.0), (1, -w / 2, 1.0), (1, w / 2, -1.0), (2, 0.0, 1.0),
                  (2, plate_height, -1.0))
        rows = [(int(i), int(j), float(d)) if j != WALL else (int(i), "wall", float(d), network.wall_normals[k])
                for k, (i, j, d) in enumerate(zip(network.contact_i, network.contact_j, network.overlaps))]
        for axis, where, sign in planes:
            gap = sign * (p[:, axis] - where)
            normal = np.zeros(3)
            normal[axis] = sign
            rows += [(int(i), "wall", float(r[i] - gap[i]), normal) for i in np.flatnonzero(gap < r)]
        return ContactNetwork.from_arrays(p, r, rows, masses=network.masses, ids=network.ids)


def dump_lines() -> list[str]:
    """The final atom dump and contact dump (12 significant digits) that packing.py reads (the
    ``compute pgl`` of the contacts must be defined before the first run)."""
    return [f"dump da all custom 1 {ATOM_DUMP} id x y z radius mass",
            'dump_modify da format "%d %.12g %.12g %.12g %.12g %.12g"',
            f"dump dl all local 1 {PAIR_DUMP} c_pgl[1] c_pgl[2] c_pgl[3] c_pgl[4]",
            'dump_modify dl format "%.12g %.12g %.12g %.12g"',
            "run 0", "undump da", "undump dl"]


def _wall_contacts(network) -> np.ndarray:
    from demdt.verify.packing import WALL

    w = network.contact_j == WALL
    return np.bincount(network.contact_i[w], minlength=network.size)
