"""The silo-discharge case of `demdt verify` (issue 10, section 1, case 2): glass beads through an orifice.

What a DEM engineer measures in a silo or hopper is the mass flow rate W (kg/s) through the outlet,
and checks it against Beverloo's correlation for a flat-bottomed silo with a circular orifice
(Beverloo, Leniger & van de Velde, Chem. Eng. Sci. 15 (1961) 260; Nedderman, *Statics and
Kinematics of Granular Materials*, 1992, ch. 10):

    W = C rho_b sqrt(g) (D - k d)^(5/2),   C = 0.58 (0.55-0.65), k = 1.5 (1-3)

with rho_b = phi rho the bulk density of the fill, D the orifice diameter and d the bead diameter;
W does not depend on the fill height once the fill is higher than about the orifice (unlike a
liquid), which is why the rate is steady over most of the discharge.

Set-up (SI; written from the LIGGGHTS 3.8 manual, no example script used):

* a square silo of side ``box_width`` (walls: ``fix wall/gran ... primitive`` xplane and yplane),
  standing on a flat bottom at z = 0 with a centred orifice of diameter ``orifice_diameter``: an ASCII
  STL (:func:`plate_mesh`, the square annulus between the sides and a regular ``segments``-gon of the
  same area as the circle) made a wall by ``fix wall/gran ... mesh``;
* filling is deterministic: the beads are created with ``create_atoms 1 single`` at the lowest points
  of a cubic lattice of spacing 2.2 r inside the silo, each moved by a uniform jitter of at most
  0.02 r drawn from ``numpy.random.default_rng(seed)`` (as in :mod:`demdt.verify.drum`: the count and
  the positions depend on the case alone, the same at every time step, with no initial overlaps);
* the beads settle for ``settle_time`` on a closed bottom (a ``zplane`` primitive wall at z = 0);
  then the plate with the orifice is made a wall and the closed bottom is removed: the outlet opens
  at t = 0 of the discharge. A bead that has fallen 3 d below the plate leaves the box
  (``boundary f f f``, ``thermo_modify lost ignore``): the atom count N(t) is what is left, and the
  discharged mass is m (N(0) - N(t));
* gravity -z, ``fix nve/sphere``, ``pair_style gran model hertz tangential history``, one material
  for beads and walls; thermo (step, atoms, translational and rotational KE) every sample interval.

Observables: the mass flow rate, and the kinetic energies over the same window. Per sample interval, r_k = m (N_(k-1) - N_k) / (t_k - t_(k-1)).
The steady window runs from the time a fraction :data:`WINDOW` [0] of the charge has left to the
time a fraction [1] has left (the start-up of the flow and the end of the discharge, when the fill
falls below the orifice's size, are excluded). W is the block average of r_k over that window
(:func:`demdt.verify.stats.block_average`, startup fraction 0): the mean of r_k is the slope of the
discharged mass over the window, and the blocking standard error accounts for the correlation of
the intermittent flow. The bulk density for Beverloo's W is measured on the settled fill at the
opening (:func:`demdt.verify.bed.packing_fraction` of the core of the fill: d in from the
side walls, from 2 d above the floor to 2 d below the highest bead centre).

The default glass is the ``glass`` preset (rho, nu, mu) with e = 0.9 and Young's modulus reduced to
50 MPa, as DEM silo studies do to afford the step (a silo's flow rate is insensitive to E); beads of
r = 3 mm, D = 6 d in a silo 12 d wide, so a quick run stays under half a minute on one core.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from demdt.errors import DemdtInputError, check_real
from demdt.model.contactset import ContactSet
from demdt.model.materials import Material
from demdt.model.options import parse_count
from demdt.verify.bed import packing_fraction
from demdt.verify.case import CaseRun
from demdt.verify.cases import register
from demdt.verify.granular import (COUNT_LIMIT, GRAVITY, check_bead_fields, default_glass, lattice_fill,
                                   bead_box_lines, bead_lines, run_case_script, script_steps, thermo_columns,
                                   triangle_mesh)
from demdt.verify.packing import parse_snapshot
from demdt.verify.stats import block_average

BEVERLOO_C = 0.58
"""Beverloo's discharge coefficient (0.55-0.65 in the literature)."""
BEVERLOO_K = 1.5
"""Beverloo's empty-annulus coefficient k of (D - k d) (1-3; 1.5 the usual value)."""
WINDOW = (0.1, 0.6)
"""The steady window: from this fraction of the charge discharged to that one."""
BLOW_UP_FACTOR = 10.0
"""``unstable`` when the kinetic energy exceeds this many times M g H (every bead falling the whole silo)."""
MESH_FILE = "plate.stl"
LOG_FILE = "hopper.log"
DUMP_FILE = "fill.dump"
_HEADER = ("Step", "Atoms", "KinEng", "rke")


def plate_mesh(width: float, orifice_diameter: float, segments: int):
    """The silo's bottom at z = 0: the square [-w/2, w/2]^2 minus a regular ``segments``-gon (a multiple
    of 4) of the circle's area pi D^2 / 4, centred; normals +z (towards the beads). Each polygon vertex
    is joined to its radial projection on the square, so the square's corners are vertices too."""
    w = check_real("box_width", width, low=0.0)
    d = check_real("orifice_diameter", orifice_diameter, low=0.0, high=w, high_open=True)
    n = parse_count(segments, "segments", 8, COUNT_LIMIT)
    if n % 4:
        raise DemdtInputError("segments", segments, "expected a multiple of 4 (the square's corners are vertices)")
    r_poly = d / 2 * math.sqrt(2 * math.pi / (n * math.sin(2 * math.pi / n)))  # equal area
    if r_poly >= w / 2:
        raise DemdtInputError("orifice_diameter", orifice_diameter, f"must leave a rim inside the box width {w:g} m")
    ang = 2 * math.pi * np.arange(n) / n + math.pi / 4
    inner = np.stack([r_poly * np.cos(ang), r_poly * np.sin(ang), np.zeros(n)], axis=1)
    scale = (w / 2) / np.max(np.abs(inner[:, :2]), axis=1)
    outer = inner * scale[:, None]
    tris = []
    for j in range(n):
        k = (j + 1) % n
        tris.append((inner[j], outer[j], outer[k]))
        tris.append((inner[j], outer[k], inner[k]))
    return triangle_mesh(tris)


@register
@dataclass(frozen=True)
class HopperCase:
    """A flat-bottomed square silo discharging equal beads through a centred circular orifice (SI).

    material : beads and walls (default :func:`demdt.verify.granular.default_glass`); bead_radius r, m; n_beads >= 1;
    box_width : the silo's side, m; orifice_diameter D, m (at least 4 bead diameters: below that
    the orifice clogs); segments : the orifice polygon's sides (a multiple of 4);
    settle_time : s before the outlet opens; seed : the jitter's seed (integer >= 0).
    """

    name: ClassVar[str] = "hopper"
    description: ClassVar[str] = "glass beads discharging from a flat-bottomed silo: mass flow rate vs Beverloo"
    observables: ClassVar[dict[str, str]] = {
        "mass_flow_rate": "mass flow rate through the orifice over the steady window (10-60 % discharged), kg/s",
        "ke_trans": "translational kinetic energy of the beads, mean over the steady window, J",
        "ke_rot": "rotational kinetic energy of the beads, mean over the steady window, J",
    }
    """All three are one number per run (``scalars``) with a blocking standard error (``scalar_stderr``),
    over the steady window of the discharge (module docstring)."""

    material: Material = field(default_factory=default_glass)
    bead_radius: float = 0.003
    n_beads: int = 1200
    box_width: float = 0.072
    orifice_diameter: float = 0.036
    segments: int = 32
    settle_time: float = 0.3
    seed: int = 2024

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)
        check_bead_fields(self, 1)
        set_("orifice_diameter", check_real("orifice_diameter", self.orifice_diameter, low=8 * self.bead_radius,
                                            low_open=False, high=self.box_width - 4 * self.bead_radius))
        set_("segments", parse_count(self.segments, "segments", 8, COUNT_LIMIT))
        self.mesh()   # segments a multiple of 4, or DemdtInputError

    # -- derived ----------------------------------------------------------------------------------
    @property
    def bead_mass(self) -> float:
        return self.material.sphere_mass(self.bead_radius)

    @property
    def fill_height(self) -> float:
        """The initial lattice's top (m), which sets the box height."""
        return float(self.initial_positions()[:, 2].max()) + self.bead_radius

    def mesh(self):
        return plate_mesh(self.box_width, self.orifice_diameter, self.segments)

    def initial_positions(self) -> np.ndarray:
        """(n_beads, 3) m (:func:`demdt.verify.granular.lattice_fill`)."""
        return lattice_fill(self.n_beads, self.bead_radius, self.box_width, self.seed)

    def contacts(self) -> ContactSet:
        """Bead-bead and bead-wall contacts, one material."""
        return ContactSet.of_sizes(self.material, [self.bead_radius], self.material, wall=True)

    def speed_range(self) -> tuple[float, float]:
        """(sqrt(g d), sqrt(2 g H)) m/s: a bead's speed after falling about its diameter, the typical
        contact speed in the discharging flow; and a bead falling the initial lattice's whole height H,
        the hardest impact of the filling."""
        d = 2 * self.bead_radius
        return math.sqrt(GRAVITY * d), math.sqrt(2 * GRAVITY * self.fill_height)

    def beverloo_rate(self, packing_fraction: float) -> float:
        """W = C phi rho sqrt(g) (D - k d)^(5/2), kg/s (module docstring)."""
        phi = check_real("packing_fraction", packing_fraction, low=0.0, high=1.0)
        d = 2 * self.bead_radius
        return BEVERLOO_C * phi * self.material.density * math.sqrt(GRAVITY) * (self.orifice_diameter - BEVERLOO_K * d) ** 2.5

    def default_time(self, quick: bool) -> float:
        """Discharge time after the outlet opens, s: past 60 % discharged at Beverloo's rate (phi = 0.6),
        with a margin (quick: 1.3 x; full: the whole charge, 1.6 x)."""
        t60 = 0.6 * self.n_beads * self.bead_mass / self.beverloo_rate(0.6)
        return round((1.3 * t60) if quick else (1.6 * t60 / 0.6), 3)

    # -- the script ---------------------------------------------------------------------------------
    def script(self, time_step: float, simulated_time: float, sample_interval: float) -> str:
        """A complete LIGGGHTS 3.8 input: settle ``settle_time``, open, discharge ``simulated_time``."""
        dt, settle, steps, every = script_steps(time_step, simulated_time, sample_interval, self.settle_time)
        r, w = self.bead_radius, self.box_width
        top = self.fill_height + 2 * r
        m = self.material
        lines = bead_box_lines(LOG_FILE, m, r, w, -6 * r, top, dt)
        for k, (axis, pos) in enumerate((("xplane", -w / 2), ("xplane", w / 2), ("yplane", -w / 2), ("yplane", w / 2))):
            lines.append(f"fix side{k} all wall/gran model hertz tangential history primitive type 2 {axis} {pos:.12g}")
        lines.append("fix plug all wall/gran model hertz tangential history primitive type 2 zplane 0.0")
        lines += bead_lines(self.initial_positions(), r, m.density)
        lines += ["thermo_style custom step atoms ke c_rke", "thermo_modify lost ignore norm no",
                  f"thermo {every}", f"run {settle}",
                  f"write_dump all custom {DUMP_FILE} id x y z radius mass modify format "
                  "\"%d %.12g %.12g %.12g %.12g %.12g\"",
                  f"fix plate all mesh/surface file {MESH_FILE} type 2",
                  "fix platewall all wall/gran model hertz tangential history mesh n_meshes 1 meshes plate",
                  "unfix plug", f"run {steps}"]
        return "\n".join(lines) + "\n"

    @property
    def n_particles(self) -> int:
        return self.n_beads

    def run(self, time_step: float, simulated_time: float, *, np: int = 1, timeout: float = 600.0) -> CaseRun:
        """Settle, open and discharge for ``simulated_time`` s at ``time_step`` s.

        time: s since the outlet opened; series: discharged_mass (kg), translational_ke, rotational_ke (J);
        scalars (with scalar_stderr where marked *): mass_flow_rate*, ke_trans*, ke_rot* (block averages
        over the steady window), beverloo_rate (kg/s, at the measured packing fraction),
        packing_fraction (of the settled fill), window_start, window_end (s)."""
        return CaseRun(**self.simulate(time_step, simulated_time, processes=np, timeout=timeout))

    def simulate(self, time_step, simulated_time, *, processes=1, timeout=600.0, sample_interval=None, engine=None) -> dict:
        """The fields of a CaseRun (see :meth:`run`) as a dict; ``sample_interval`` s (default
        simulated_time / 400), ``engine`` (default LIGGGHTS)."""
        interval = simulated_time / 400 if sample_interval is None else sample_interval
        text = self.script(time_step, simulated_time, interval)
        res = run_case_script(text, inputs={MESH_FILE: self.mesh().ascii_stl("plate")},
                              outputs=(LOG_FILE, DUMP_FILE), timeout=timeout, np=processes, engine=engine,
                              prefix="demdt-hopper-")
        return _outcome(self, time_step, res, round(self.settle_time / time_step), round(simulated_time / time_step))


def _outcome(case: HopperCase, dt: float, res, settle_steps: int, steps: int) -> dict:
    out = dict(time_step=dt, status=res.status, message=res.message, n_particles=case.n_beads,
               wall_time_s=res.wall_time_s, time=np.zeros(0), series={}, scalars={})
    data = thermo_columns(res.files.get(LOG_FILE) or res.output, _HEADER)
    if len(data):
        _, keep = np.unique(data[:, 0], return_index=True)
        data = data[np.sort(keep)]
    if res.status != "ok":
        return out
    if not len(data) or data[-1, 0] != settle_steps + steps:
        return {**out, "status": "failed", "message": f"the thermo output stops before step {settle_steps + steps}"}
    if not np.all(np.isfinite(data)):
        return {**out, "status": "unstable", "message": "a non-finite kinetic energy"}
    before, after = data[data[:, 0] <= settle_steps], data[data[:, 0] >= settle_steps]
    if np.any(before[:, 1] != case.n_beads):
        return {**out, "status": "lost-atoms", "message": f"{case.n_beads - int(before[:, 1].min())} beads lost "
                                                         "before the outlet opened"}
    ke = data[:, 2] + data[:, 3]
    limit = BLOW_UP_FACTOR * case.n_beads * case.bead_mass * GRAVITY * (case.fill_height + 6 * case.bead_radius)
    if ke.max() > limit:
        return {**out, "status": "unstable", "message": f"kinetic energy {ke.max():.3g} J above {limit:.3g} J"}
    t = (after[:, 0] - settle_steps) * dt
    n = after[:, 1]
    rate = case.bead_mass * -np.diff(n) / np.diff(t)     # over (t_(k-1), t_k], k >= 1
    spheres = _atoms(res.files[DUMP_FILE])
    d, a = 2 * case.bead_radius, case.box_width / 2 - 2 * case.bead_radius
    z_top = float(spheres[:, 2].max())
    if z_top - 2 * d <= 3 * d:
        return {**out, "status": "failed", "message": f"the settled fill is {z_top:.3g} m high: too shallow for "
                                                      "a core 2 d from the floor and the surface"}
    phi = packing_fraction(spheres, ((-a, a), (-a, a), (2 * d, z_top - 2 * d)))
    scalars = {"packing_fraction": phi, "beverloo_rate": case.beverloo_rate(phi)}
    gone = (case.n_beads - n) / case.n_beads
    inside = np.flatnonzero((gone >= WINDOW[0]) & (gone <= WINDOW[1]))
    # series names differ from the observables': these are the whole discharge, those the steady window
    out = {**out, "time": t, "series": {"discharged_mass": case.bead_mass * (case.n_beads - n),
                                        "translational_ke": after[:, 2], "rotational_ke": after[:, 3]}}
    if gone[-1] < WINDOW[1] or len(inside) < 33:
        return {**out, "scalars": scalars, "status": "failed",
                "message": f"{100 * gone[-1]:.0f} % discharged, {len(inside)} samples in the steady window: "
                           f"run longer (at least {100 * WINDOW[1]:.0f} % and 33 samples) or sample more often"}
    k = inside[1:]
    stats = {"mass_flow_rate": block_average(rate[k - 1], t[k], startup_fraction=0.0),
             "ke_trans": block_average(after[k, 2], t[k], startup_fraction=0.0),
             "ke_rot": block_average(after[k, 3], t[k], startup_fraction=0.0)}
    scalars.update({name: st.mean for name, st in stats.items()})
    scalars.update(window_start=float(t[inside[0]]), window_end=float(t[inside[-1]]))
    return {**out, "scalars": scalars, "scalar_stderr": {name: st.stderr for name, st in stats.items()}}


def _atoms(dump_text: str) -> np.ndarray:
    """(n, 4) x, y, z, radius of the last snapshot of a ``dump custom`` with those columns."""
    _, names, rows = parse_snapshot(dump_text, "ATOMS", DUMP_FILE)
    return rows[:, [names.index(k) for k in ("x", "y", "z", "radius")]]
