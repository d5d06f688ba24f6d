"""Velocity-Verlet stability of a packing: per-body stiffness from its contacts (docs/packing.md).

The binary collision's stability limit is not the packing's: a body held by several contacts is
stiffer than one contact, and the tangential springs add a rotational mode. As YADE's
``GlobalStiffnessTimeStepper`` does, each body gets

* a translational stiffness matrix  K_i   = sum_c k_n n n^T + k_t (I - n n^T)        (N/m),
* a rotational stiffness matrix     K_r,i = sum_c k_t R_i^2 (I - n n^T)              (N m/rad),

summed over its contacts c (unit normal n, lever arm R_i = the body's radius), and the critical
step of velocity Verlet is h*(zeta) / omega with omega^2 = 2 lambda_max(K_i) / m_i (translation) or
2 lambda_max(K_r,i) / I_i (rotation, I = 2/5 m R^2). h*(zeta) = omega dt_crit of one linear
oscillator (:func:`demdt.integrators.stability_limit`; 2 undamped). The factor 2 in omega^2 is
YADE's sqrt(2)/omega: the neighbours move in antiphase, so a single pair of equal spheres gets
exactly demdt's binary-collision limit h*/sqrt(k_n/m*), m* = m/2, and so does the antiphase mode
of a simple cubic lattice. Translation-rotation coupling is not included (as in YADE).

Contact stiffness at the static overlap delta, from demdt's laws (SI):
Hertz-Mindlin k_n = dF/d(delta) = 3/2 k_H sqrt(delta) = 2 E* sqrt(R* delta) (k_H from
:func:`demdt.laws.hertz.hertz_coefficient`), k_t = 8 G* sqrt(R* delta) (Mindlin, no slip; G* of
:class:`demdt.Pair`); linear k_n = K (explicit, or LIGGGHTS ``model hooke`` at a characteristic
velocity), k_t = ratio k_n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DemdtInputError, check_array, check_choice, check_real
from ..integrators import stability_limit
from ..laws import get_law
from ..model.materials import Material
from ..model.pair import Pair

WALL = -1
"""``contact_j`` of a sphere-wall contact."""
NEIGHBOUR_FACTOR = 2.0
"""omega^2 = NEIGHBOUR_FACTOR K / m: the neighbours in antiphase (YADE's sqrt(2)/omega)."""


@dataclass(frozen=True)
class ContactNetwork:
    """A packing: bodies (SI) and their contacts, validated. Build with :meth:`from_arrays`.

    positions (N, 3) m; radii (N,) m; masses (N,) kg; contact_i, contact_j (M,) body indices
    (contact_j = :data:`WALL` for a wall); overlaps (M,) m, >= 0; wall_normals (M, 3) the unit
    normal from the wall towards body i (NaN rows for sphere-sphere contacts); ids (N,) the
    bodies' labels (LIGGGHTS atom ids; default 0..N-1).
    """

    positions: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    contact_i: np.ndarray
    contact_j: np.ndarray
    overlaps: np.ndarray
    wall_normals: np.ndarray
    ids: np.ndarray

    @classmethod
    def from_arrays(cls, positions, radii, contacts, *, masses=None, densities=None, ids=None) -> "ContactNetwork":
        """``contacts``: rows (i, j, overlap) with j a body index or ``"wall"`` then a 4th item, the
        wall's unit normal towards i. ``masses`` (kg) or ``densities`` (kg/m^3, m = 4/3 pi R^3 rho)."""
        pos = np.asarray(check_array("positions", positions), dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise DemdtInputError("positions", f"shape {pos.shape}", "expected an (N, 3) array of body centres (m)")
        n = pos.shape[0]
        r = _per_body("radii", radii, n)
        if (masses is None) == (densities is None):
            raise DemdtInputError("masses", "both" if masses is not None else None,
                                  "give exactly one of masses (kg) or densities (kg/m^3)")
        m = _per_body("masses", masses, n) if masses is not None else \
            4.0 / 3.0 * math.pi * r**3 * _per_body("densities", densities, n)
        lab = np.arange(n) if ids is None else np.asarray(ids)
        if lab.shape != (n,):
            raise DemdtInputError("ids", f"shape {lab.shape}", f"expected one id per body ({n})")
        ci, cj, dl, wn = [], [], [], []
        for k, row in enumerate(contacts):
            row = tuple(row)
            if len(row) not in (3, 4):
                raise DemdtInputError(f"contacts[{k}]", row, "expected (i, j, overlap) or (i, 'wall', overlap, normal)")
            i = _body_index(f"contacts[{k}].i", row[0], n)
            if isinstance(row[1], str):
                check_choice(f"contacts[{k}].j", row[1], ("wall",))
                if len(row) != 4:
                    raise DemdtInputError(f"contacts[{k}].normal", None, "a wall contact needs the wall's unit normal")
                nv = np.asarray(check_array(f"contacts[{k}].normal", row[3]), dtype=float)
                if nv.shape != (3,) or abs(np.linalg.norm(nv) - 1.0) > 1e-9:
                    raise DemdtInputError(f"contacts[{k}].normal", nv.tolist(), "expected a unit 3-vector")
                j = WALL
            else:
                j = _body_index(f"contacts[{k}].j", row[1], n)
                if j == i:
                    raise DemdtInputError(f"contacts[{k}].j", row[1], "a body cannot touch itself")
                nv = np.full(3, np.nan)
            d = check_real(f"contacts[{k}].overlap", row[2], low=0.0, low_open=False)
            ci.append(i), cj.append(j), dl.append(d), wn.append(nv)
        for k in range(len(ci)):
            if cj[k] != WALL and np.allclose(pos[ci[k]], pos[cj[k]]):
                raise DemdtInputError(f"contacts[{k}]", (ci[k], cj[k]), "the two bodies have the same centre")
        return cls(pos, r, m, np.asarray(ci, dtype=int), np.asarray(cj, dtype=int), np.asarray(dl, dtype=float),
                   np.asarray(wn, dtype=float).reshape(-1, 3), lab)

    @property
    def size(self) -> int:
        return self.positions.shape[0]

    def normals(self) -> np.ndarray:
        """(M, 3) unit normals pointing from j (or the wall) to i."""
        out = self.wall_normals.copy()
        pair = self.contact_j != WALL
        d = self.positions[self.contact_i[pair]] - self.positions[self.contact_j[pair]]
        out[pair] = d / np.linalg.norm(d, axis=1)[:, None]
        return out

    def coordination(self) -> np.ndarray:
        """(N,) number of contacts of each body (walls included)."""
        z = np.bincount(self.contact_i, minlength=self.size)
        pair = self.contact_j != WALL
        return z + np.bincount(self.contact_j[pair], minlength=self.size)


def _per_body(name, value, n):
    arr = check_array(name, value, low=0.0)
    if arr.shape != (n,):
        raise DemdtInputError(name, f"shape {arr.shape}", f"expected one value per body ({n})")
    return arr


def _body_index(name, value, n):
    integral = isinstance(value, (int, float, np.number)) and not isinstance(value, bool) and float(value).is_integer()
    if not integral:
        raise DemdtInputError(name, value, f"expected a body index in [0, {n - 1}]")
    if not 0 <= int(value) < n:
        raise DemdtInputError(name, value, f"unknown body: expected an index in [0, {n - 1}]")
    return int(value)


# ------------------------------------------------------------------------------- contact stiffness
def contact_stiffnesses(network: ContactNetwork, material: Material, *, law: str = "hertz-mindlin",
                        wall_material: Material | None = None, stiffness: float | None = None,
                        characteristic_velocity: float | None = None,
                        tangential_ratio: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(k_n, k_t) of every contact (N/m) at its static overlap; all bodies of ``material``.

    The law's own :meth:`~demdt.laws.HertzLaw.static_stiffnesses`: Hertz-Mindlin k_n = 3/2 k_H sqrt(delta),
    k_t = 8 G* sqrt(R* delta); linear k_n = ``stiffness`` or LIGGGHTS' hooke rule at
    ``characteristic_velocity`` (m/s), k_t = ``tangential_ratio`` k_n (required here: LIGGGHTS' hooke
    has 1 or 2/7, so the caller states which).
    """
    the_law = get_law(law)
    if stiffness is not None and not the_law.takes_stiffness or (
            tangential_ratio is not None and the_law.tangential_stiffness_ratio is None):
        raise DemdtInputError("stiffness" if stiffness is not None else "tangential_ratio",
                              stiffness if stiffness is not None else tangential_ratio,
                              "applies to the linear law only; Hertz-Mindlin takes k_n, k_t from E*, G*, R*")
    if the_law.tangential_stiffness_ratio is not None:
        if tangential_ratio is None:
            raise DemdtInputError("tangential_ratio", None, "the linear law needs k_t/k_n, a real number > 0")
        tangential_ratio = check_real("tangential_ratio", tangential_ratio, low=0.0)
    if stiffness is not None:
        stiffness = check_real("stiffness", stiffness, low=0.0)
    kn = np.empty(network.overlaps.shape)
    kt = np.empty(network.overlaps.shape)
    pairs: dict = {}
    for c, (i, j, d) in enumerate(zip(network.contact_i, network.contact_j, network.overlaps)):
        key = (network.radii[i], None if j == WALL else network.radii[j])
        if key not in pairs:
            p = (Pair.sphere_wall(material, key[0], wall_material) if j == WALL
                 else Pair.spheres(material, key[0], material, key[1]))
            pairs[key] = (p, the_law.constants(p, stiffness=stiffness, characteristic_velocity=characteristic_velocity))
        p, constants = pairs[key]
        kn[c], kt[c] = the_law.static_stiffnesses(p, constants, d, tangential_ratio)
    return kn, kt


def hertz_mindlin_stiffness(pair: Pair, overlap: float) -> tuple[float, float]:
    """(k_n, k_t) N/m of one Hertz-Mindlin contact at the static overlap (m): the tangent
    k_n = 3/2 k_H sqrt(delta) and Mindlin's no-slip k_t = 8 G* sqrt(R* delta)
    (:meth:`demdt.laws.HertzLaw.static_stiffnesses`)."""
    law = get_law("hertz-mindlin")
    return law.static_stiffnesses(pair, law.constants(pair), overlap)


def isotropic_body_steps(normal_stiffness: float, tangential_stiffness: float, mass: float, radius: float,
                         coordination: float, damping_ratio: float = 0.0) -> tuple[float, float]:
    """(translational, rotational) velocity-Verlet steps (s) of a body with ``coordination`` Z equal
    contacts whose normals are spread isotropically: sum_c n n^T = Z/3 I, so
    K = Z/3 (k_n + 2 k_t) I and K_r = 2Z/3 k_t R^2 I, then as :func:`packing_stability`
    (omega^2 = 2 lambda / inertia, I = 2/5 m R^2). Exact for the simple cubic (Z = 6) and FCC
    (Z = 12) lattices, whose normals sum to Z/3 I."""
    z = check_real("coordination", coordination, low=0.0)
    zeta = check_real("damping_ratio", damping_ratio, low=0.0, low_open=False)
    h_star = stability_limit("velocity-verlet", 1.0, zeta)
    k_trans = z / 3.0 * (normal_stiffness + 2.0 * tangential_stiffness)
    k_rot = 2.0 * z / 3.0 * tangential_stiffness * radius**2
    return (float(_steps(h_star, np.asarray(k_trans), mass)),
            float(_steps(h_star, np.asarray(k_rot), 0.4 * mass * radius**2)))


def body_stiffness_matrices(network: ContactNetwork, normal_stiffness, tangential_stiffness):
    """(translational (N, 3, 3) N/m, rotational (N, 3, 3) N m/rad) stiffness matrices of every body."""
    n_hat = network.normals()
    nn = n_hat[:, :, None] * n_hat[:, None, :]
    eye = np.eye(3)[None]
    kn = np.asarray(normal_stiffness, dtype=float)[:, None, None]
    kt = np.asarray(tangential_stiffness, dtype=float)[:, None, None]
    k_c = kn * nn + kt * (eye - nn)
    shear = kt * (eye - nn)
    trans = np.zeros((network.size, 3, 3))
    rot = np.zeros((network.size, 3, 3))
    r = network.radii
    np.add.at(trans, network.contact_i, k_c)
    np.add.at(rot, network.contact_i, shear * (r[network.contact_i] ** 2)[:, None, None])
    pair = network.contact_j != WALL
    j = network.contact_j[pair]
    np.add.at(trans, j, k_c[pair])
    np.add.at(rot, j, shear[pair] * (r[j] ** 2)[:, None, None])
    return trans, rot


# ------------------------------------------------------------------------------- the estimate
@dataclass(frozen=True)
class PackingStability:
    """Result of :func:`packing_stability` (SI). Per-body arrays have one entry per body.

    translational_stiffness / rotational_stiffness: largest eigenvalue of K_i (N/m) / K_r,i (N m/rad);
    translational_step / rotational_step / critical_step: velocity-Verlet limits (s), inf without
    contacts; coordination: contacts per body. critical_body: index of the body with the smallest
    critical_step (None if no body has a contact), critical_mode "translation" or "rotation" (or
    "none"), critical_id its label. binary_step: demdt's binary-collision limit h*/sqrt(k_n/m*) of the
    critical body's stiffest contact (its overlap, its pair's m*); ratio = step / binary_step.
    """

    translational_stiffness: np.ndarray
    rotational_stiffness: np.ndarray
    translational_step: np.ndarray
    rotational_step: np.ndarray
    critical_step_per_body: np.ndarray
    coordination: np.ndarray
    step: float
    critical_body: int | None
    critical_id: object
    critical_mode: str
    mean_coordination: float
    binary_step: float
    ratio_to_binary: float
    damping_ratio: float

    def summary(self) -> str:
        """A few lines for a report."""
        if self.critical_body is None:
            return ("no body has a contact: no stiffness-based stability limit (critical step infinite); "
                    "the step is set by the collisions alone")
        return (f"packing stability limit (velocity Verlet, zeta={self.damping_ratio:g}): {self.step:.4g} s, "
                f"body {self.critical_id} ({self.critical_mode}, {int(self.coordination[self.critical_body])} contacts); "
                f"mean coordination {self.mean_coordination:.3g}; "
                f"{self.ratio_to_binary:.4g} x the binary-collision limit {self.binary_step:.4g} s")


def packing_stability(network: ContactNetwork, normal_stiffness, tangential_stiffness, *,
                      damping_ratio: float = 0.0) -> PackingStability:
    """Per-body critical steps of velocity Verlet and the most critical body (module doc)."""
    zeta = check_real("damping_ratio", damping_ratio, low=0.0, low_open=False)
    kn = check_array("normal_stiffness", normal_stiffness, low=0.0, low_open=False) if len(network.overlaps) else np.zeros(0)
    kt = check_array("tangential_stiffness", tangential_stiffness, low=0.0, low_open=False) if len(network.overlaps) else np.zeros(0)
    if kn.shape != network.overlaps.shape or kt.shape != network.overlaps.shape:
        raise DemdtInputError("normal_stiffness", f"shape {kn.shape}/{kt.shape}",
                              f"expected one value per contact ({network.overlaps.size})")
    h_star = stability_limit("velocity-verlet", 1.0, zeta)  # omega dt_crit of one oscillator
    trans, rot = body_stiffness_matrices(network, kn, kt)
    lam_t = np.linalg.eigvalsh(trans)[:, -1]
    lam_r = np.linalg.eigvalsh(rot)[:, -1]
    inertia = 0.4 * network.masses * network.radii**2
    dt_t = _steps(h_star, lam_t, network.masses)
    dt_r = _steps(h_star, lam_r, inertia)
    dt = np.minimum(dt_t, dt_r)
    z = network.coordination()
    mean_z = float(z.mean())
    if not np.isfinite(dt).any():
        return PackingStability(lam_t, lam_r, dt_t, dt_r, dt, z, math.inf, None, None, "none", mean_z,
                                math.inf, math.nan, zeta)
    b = int(np.argmin(dt))
    mode = "translation" if dt_t[b] <= dt_r[b] else "rotation"
    mine = np.flatnonzero((network.contact_i == b) | (network.contact_j == b))
    c = int(mine[np.argmax(kn[mine])])
    other = network.contact_j[c] if network.contact_i[c] == b else network.contact_i[c]
    m_star = network.masses[b] if other == WALL else \
        network.masses[b] * network.masses[other] / (network.masses[b] + network.masses[other])
    binary = h_star / math.sqrt(kn[c] / m_star) if kn[c] > 0 else math.inf
    return PackingStability(lam_t, lam_r, dt_t, dt_r, dt, z, float(dt[b]), b, network.ids[b].item(), mode,
                            mean_z, binary, float(dt[b]) / binary, zeta)


def _steps(h_star, stiffness, inertia):
    with np.errstate(divide="ignore"):
        return np.where(stiffness > 0.0, h_star / np.sqrt(NEIGHBOUR_FACTOR * stiffness / inertia), np.inf)


# ------------------------------------------------------------------------------- LIGGGHTS dumps
LOCAL_KEYWORD_WIDTHS = {"pos": 6, "vel": 6, "id": 3, "force": 3, "force_normal": 3, "force_tangential": 3,
                        "torque": 3, "contactArea": 1, "delta": 1, "heatFlux": 1}
"""Columns of ``compute pair/gran/local`` per keyword, in the order the LIGGGHTS 3.8 manual says the
compute writes them whatever the order given; ``delta``, missing from the manual's list, comes after
contactArea (checked by running LIGGGHTS 3.8 in the tests). ``history`` is left out: its width
depends on the pair style."""


def read_liggghts_dump(atom_dump, local_dump, *, keywords=("id", "delta")) -> ContactNetwork:
    """A :class:`ContactNetwork` from the last snapshot of a LIGGGHTS atom dump and a local dump.

    atom_dump: ``dump custom`` with columns id, x, y, z, radius and mass (or density), SI units.
    local_dump: ``dump local`` of ``compute pair/gran/local`` with the ``keywords`` it was given;
    ``id`` is required; the overlap is the ``delta`` column, or R_i + R_j - |x_i - x_j| from the atom
    dump when ``delta`` was not computed. Both snapshots must have the same timestep.
    """
    return network_from_dump_text(_read(Path(atom_dump)), _read(Path(local_dump)), keywords=keywords,
                                  sources=(str(atom_dump), str(local_dump)))


def network_from_dump_text(atom_text: str, local_text: str, *, keywords=("id", "delta"),
                           sources=("atom dump", "local dump")) -> ContactNetwork:
    """:func:`read_liggghts_dump` of the two dumps' text; errors name ``sources``."""
    atom_dump, local_dump = sources
    step_a, names, rows = parse_snapshot(atom_text, "ATOMS", atom_dump)
    need = {"id", "x", "y", "z", "radius"}
    missing = sorted(need - set(names)) + ([] if {"mass", "density"} & set(names) else ["mass"])
    if missing:
        raise DemdtInputError(f"{atom_dump}: ITEM: ATOMS", " ".join(names), "needs columns " + ", ".join(missing))
    col = {k: names.index(k) for k in names}
    atom_ids = rows[:, col["id"]].astype(np.int64)
    index = {int(a): k for k, a in enumerate(atom_ids)}
    if len(index) != len(atom_ids):
        raise DemdtInputError(f"{atom_dump}: id", "duplicates", "every atom id must appear once")
    pos = rows[:, [col["x"], col["y"], col["z"]]]
    radii = rows[:, col["radius"]]
    bodies = {"masses": rows[:, col["mass"]]} if "mass" in col else {"densities": rows[:, col["density"]]}

    for kw in keywords:
        check_choice("keywords", kw, LOCAL_KEYWORD_WIDTHS)
    if "id" not in keywords:
        raise DemdtInputError("keywords", list(keywords), "compute pair/gran/local needs the id keyword")
    offset, start = 0, {}
    for kw in LOCAL_KEYWORD_WIDTHS:
        if kw in keywords:
            start[kw] = offset
            offset += LOCAL_KEYWORD_WIDTHS[kw]
    step_l, names_l, entries = parse_snapshot(local_text, "ENTRIES", local_dump)
    if len(names_l) != offset:
        raise DemdtInputError(f"{local_dump}: ITEM: ENTRIES", len(names_l),
                              f"keywords {' '.join(keywords)} give {offset} columns")
    if step_l != step_a:
        raise DemdtInputError(f"{local_dump}: TIMESTEP", step_l, f"must equal the atom dump's last timestep {step_a}")
    contacts = []
    for k, e in enumerate(entries):
        ij = []
        for which in (0, 1):
            a = int(e[start["id"] + which])
            if a not in index:
                raise DemdtInputError(f"{local_dump}: entry {k + 1} id{which + 1}", a, "no atom with this id in the atom dump")
            ij.append(index[a])
        i, j = ij
        d = e[start["delta"]] if "delta" in start else \
            radii[i] + radii[j] - float(np.linalg.norm(pos[i] - pos[j]))
        if d < 0.0:
            raise DemdtInputError(f"{local_dump}: entry {k + 1} overlap", d, "must be >= 0 (bodies not in contact)")
        contacts.append((i, j, d))
    return ContactNetwork.from_arrays(pos, radii, contacts, ids=atom_ids, **bodies)


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError as err:
        raise DemdtInputError("dump", str(path), f"cannot read: {err.strerror}") from None


def parse_snapshot(text: str, item: str, source: str = "dump"):
    """(timestep, column names, rows (n, k) float) of the last snapshot in the text of a LAMMPS-style
    dump; ``item`` is ``ATOMS`` or ``ENTRIES``; errors name ``source``."""
    lines = text.splitlines()
    starts = [k for k, ln in enumerate(lines) if ln.startswith("ITEM: TIMESTEP")]
    if not starts:
        raise DemdtInputError(source, "no ITEM: TIMESTEP", "expected a LIGGGHTS dump file")
    block = lines[starts[-1]:]
    try:
        step = int(block[1])
        head = next(k for k, ln in enumerate(block) if ln.startswith(f"ITEM: {item}"))
        count = next(int(block[k + 1]) for k, ln in enumerate(block) if ln.startswith("ITEM: NUMBER OF"))
        names = block[head].split()[2:]
        rows = np.array([ln.split() for ln in block[head + 1:head + 1 + count]], dtype=float).reshape(count, len(names))
    except (IndexError, StopIteration, ValueError) as err:
        raise DemdtInputError(f"{source}: line {starts[-1] + 1}", f"ITEM: {item}",
                              f"malformed last snapshot ({type(err).__name__})") from None
    return step, names, rows
