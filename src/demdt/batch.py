"""``demdt.collide``: batch binary collisions (head-on and planar oblique), exactly as a DEM engine
steps them.

Every numeric input may be an array; they broadcast together and one call runs all cases in
the compiled kernel (:mod:`demdt.kernels`). Results are a typed record of arrays with a status
per case (like scipy's ``OdeResult``): nothing is NaN without a status that says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import DemdtInputError, check_array, check_choice, check_real
from .integrators import get_integrator
from .kernels import STATUS_NAMES
from .kernels.state import (NINIT, NOUT_FLOAT, NOUT_INT, OUT_CONTACT_STEPS, OUT_MAX_OVERLAP, OUT_PEAK_FORCE,
                            OUT_PEAK_TANGENTIAL_FORCE, OUT_RESTITUTION, OUT_STATUS, OUT_STEPS, OUT_T_END, UA, UB, VA,
                            VB, WA, WB, lane_inputs)
from .laws import get_law, hertz, tangential
from .metrics import signed_restitution_error
from .oblique_reference import GEOMETRIES
from .model.materials import PAPER_STEEL, Material
from .model.pair import Pair
from .model.validity import Validity, classify_overlap
from .model.vocab import DT_BASES

HARD_STEP_LIMIT = 200_000_000
STEP_CAP_FACTOR = 20.0


@dataclass(frozen=True)
class CollisionResult:
    """One collision (SI). ``status`` is 'ok', 'unstable', 'no-separation' or 'no-contact'."""

    restitution: float
    error_percent: float
    contact_duration: float
    max_overlap: float
    peak_force: float
    steps: int
    contact_steps: int
    status: str
    message: str
    dt: float
    velocity: float
    velocity_a: float
    velocity_b: float
    target_restitution: float
    max_overlap_ratio: float
    normal_velocity_after: float = 0.0
    tangential_velocity_after: float = 0.0
    spin_a_after: float = 0.0
    spin_b_after: float = 0.0
    slip_velocity_before: float = 0.0
    slip_velocity_after: float = 0.0
    max_tangential_force: float = 0.0
    tangential_velocity: float = 0.0
    friction: float = 0.0
    spin_a: float = 0.0
    spin_b: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class CollisionResults:
    """Arrays of the broadcast input shape (SI units).

    restitution: simulated e = (v_b - v_a)_after / (v_a - v_b)_before (NaN unless status ok).
    error_percent: the paper's alpha (eq 20), 100 |e_sim - e| / e. signed_error_percent keeps the sign.
    contact_duration: s, from the analytic touch time (initial_gap / speed) to the end of contact
        interpolated linearly in overlap between the last two steps.
    max_overlap, peak_force: m, N, the largest values met at the steps.
    steps: steps run until separation; contact_steps: steps that ended in contact.
    status_code: kernel codes (0 ok, 1 unstable, 2 no-separation, 3 no-contact); status: names.
    smaller_radius: m, the radius of the pair's smaller sphere (against a wall: the sphere's), which
        :attr:`max_overlap_ratio` divides by (the validity envelope, :mod:`demdt.model.validity`).
    velocity: m/s, the normal approach speed V_n the kernel got (with ``impact_angle``: V cos(theta)).
    velocity_a, velocity_b: m/s, x velocities of a and b at the end.

    Oblique fields (frame of docs/oblique.md: normal x, tangent y, spins about +z; lab frame x, y
    also with ``geometry="turning-normal"``, where e is then the lab-frame x ratio; NaN unless ok):
    normal_velocity_after: m/s, v_a,x - v_b,x after separation (-e V_n).
    tangential_velocity_after: m/s, u' = v_a,y - v_b,y after.
    spin_a_after, spin_b_after: rad/s after.
    slip_velocity_before, slip_velocity_after: m/s, contact-point slip w = u + omega_a R_a + omega_b R_b
        (:func:`demdt.laws.tangential.slip_velocity`; the arms are R at first and last touch).
    max_tangential_force: N, peak |F_t| met at the steps.
    tangential_velocity, friction, spin_a, spin_b: the inputs resolved per case (u before, mu, rad/s).
    """

    restitution: np.ndarray
    error_percent: np.ndarray
    signed_error_percent: np.ndarray
    contact_duration: np.ndarray
    max_overlap: np.ndarray
    peak_force: np.ndarray
    steps: np.ndarray
    contact_steps: np.ndarray
    status_code: np.ndarray
    dt: np.ndarray
    velocity: np.ndarray
    velocity_a: np.ndarray
    velocity_b: np.ndarray
    target_restitution: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    max_steps: np.ndarray
    smaller_radius: np.ndarray
    law: str
    integrator: str
    no_tension: bool
    damping_rule: str
    shape: tuple = field(default=())
    normal_velocity_after: np.ndarray | None = None
    tangential_velocity_after: np.ndarray | None = None
    spin_a_after: np.ndarray | None = None
    spin_b_after: np.ndarray | None = None
    slip_velocity_before: np.ndarray | None = None
    slip_velocity_after: np.ndarray | None = None
    max_tangential_force: np.ndarray | None = None
    tangential_velocity: np.ndarray | None = None
    friction: np.ndarray | None = None
    spin_a: np.ndarray | None = None
    spin_b: np.ndarray | None = None
    tangential_engine: str = "liggghts"
    geometry: str = "fixed-normal"

    @property
    def status(self) -> np.ndarray:
        return np.asarray(STATUS_NAMES, dtype=object)[self.status_code]

    @property
    def ok(self) -> np.ndarray:
        return self.status_code == 0

    @property
    def all_ok(self) -> bool:
        return bool(np.all(self.status_code == 0))

    @property
    def max_overlap_ratio(self) -> np.ndarray:
        """Maximum overlap / smaller radius per case (dimensionless; NaN where the case did not end
        cleanly: an unstable run's overlap says nothing about the collision)."""
        with np.errstate(invalid="ignore"):
            return np.where(self.ok, self.max_overlap / self.smaller_radius, np.nan)

    def validity(self) -> Validity:
        """The validity envelope of the whole batch: the largest overlap ratio over the cases that
        ended cleanly (``unreliable`` if none did)."""
        ratio = self.max_overlap_ratio
        worst = float(np.max(ratio[np.isfinite(ratio)])) if np.any(np.isfinite(ratio)) else float("nan")
        return classify_overlap(worst)

    def __len__(self):
        return int(np.prod(self.shape)) if self.shape else 1

    def message(self, index=()) -> str:
        code = int(np.asarray(self.status_code)[index])
        steps = int(np.asarray(self.steps)[index])
        cap = int(np.asarray(self.max_steps)[index])
        return _MESSAGES[code].format(steps=steps, cap=cap)

    def __getitem__(self, index) -> CollisionResult:
        def g(a):
            return np.asarray(a)[index].item()
        return CollisionResult(g(self.restitution), g(self.error_percent), g(self.contact_duration),
                               g(self.max_overlap), g(self.peak_force), int(g(self.steps)), int(g(self.contact_steps)),
                               STATUS_NAMES[int(g(self.status_code))], self.message(index), g(self.dt),
                               g(self.velocity), g(self.velocity_a), g(self.velocity_b), g(self.target_restitution),
                               g(self.max_overlap_ratio), *(g(getattr(self, f)) for f in OBLIQUE_FIELDS))

    def records(self) -> list[CollisionResult]:
        return [self[np.unravel_index(i, self.shape)] if self.shape else self[()] for i in range(len(self))]


OBLIQUE_FIELDS = ("normal_velocity_after", "tangential_velocity_after", "spin_a_after", "spin_b_after",
                  "slip_velocity_before", "slip_velocity_after", "max_tangential_force", "tangential_velocity",
                  "friction", "spin_a", "spin_b")
"""The oblique arrays of :class:`CollisionResults`, in the order of :class:`CollisionResult`'s fields."""

_MESSAGES = {
    0: "contact ended after {steps} steps",
    1: "unstable: the state became non-finite or the overlap reached the centre distance after {steps} "
       "steps: dt is beyond what this law and integrator resolve (use a smaller dt), or the contact is "
       "too soft for this speed (the overlap would exceed R_a + R_b at any dt)",
    2: "no separation within max_steps={cap} (the spheres stayed in contact; raise max_steps or check damping)",
    3: "no contact within max_steps={cap} (initial_gap too large for the speed and dt?)",
}


def collide(material: Material | None = None, radius=0.03, *, material_b: Material | None = None, radius_b=None,
            wall: bool = False, wall_material: Material | None = None, restitution: float | None = None,
            pair: Pair | list | None = None, velocity=1.0, dt=None, dt_fraction=None, dt_basis: str = "contact",
            law: str = "hertz-mindlin", stiffness=None, stiffness_rule: str = "liggghts",
            characteristic_velocity=None, integrator: str = "velocity-verlet", no_tension: bool = False,
            damping: str = "formula", initial_gap=None, phase=None, max_steps=None, tangential_velocity=0.0,
            impact_angle=None, friction=None, spin_a=0.0, spin_b=0.0, tangential_engine: str = "liggghts",
            tangential_damping: bool = True, tangential_stiffness_ratio=None, geometry: str = "fixed-normal",
            backend: str = "numba", _trace: bool = False) -> CollisionResults:
    """Simulate head-on or planar oblique collisions of two spheres (or a sphere and a wall).

    Parameters (SI units; every numeric one may be an array, all broadcast together)
    ----------
    material, radius : sphere a (default: the paper's steel, R = 0.03 m).
    material_b, radius_b : sphere b (default: same as a). ``wall=True`` replaces b by a flat wall
        of ``wall_material`` (default: a's material).
    restitution : pair coefficient of restitution (default from the materials, see ``Pair.spheres``).
    pair : a ready :class:`Pair` or a sequence of them (then broadcast as an array axis); overrides
        material/radius arguments.
    velocity : approach speed v_a - v_b before contact, m/s, > 0.
    dt : time step, s. Or ``dt_fraction`` of the contact time named by ``dt_basis`` (see
        :data:`demdt.model.vocab.DT_BASES`).
    law : ``hertz-mindlin`` or ``linear``. stiffness (N/m, linear only) or stiffness_rule
        (``liggghts`` at ``characteristic_velocity``, default each case's own velocity; or ``rayleigh``).
    integrator : ``forward-euler``, ``symplectic-euler`` or ``velocity-verlet`` (LIGGGHTS/LAMMPS).
    no_tension : clamp the force at >= 0 (LIGGGHTS limitForce on). damping : ``formula`` (eq 10)
        or ``calibrated`` (reproduces e in continuous time also with no_tension).
    initial_gap : m between the surfaces at t = 0 (default 0, the paper's set-up), or ``phase``
        in [0, 1): the contact begins that fraction of a step after t = 0 (gap = phase v dt).
    max_steps : per-case step cap (default 20x the expected steps + 100, at most 2e8; a case that
        needs more than 1e8 steps is refused).
    tangential_velocity : u = v_a,y - v_b,y before contact, m/s (frame: docs/oblique.md; split by
        the centre-of-mass rule like the normal speed). Or ``impact_angle`` in degrees, [0, 90): then
        ``velocity`` is the impact speed |V|, V_n = V cos(theta), u = V sin(theta).
    friction : Coulomb mu >= 0 (default: the pair's ``Pair.friction``).
    spin_a, spin_b : rad/s about +z before contact (spin_b must be 0 against a wall: walls do not
        rotate). Inertia 2/5 m R^2.
    tangential_engine : ``liggghts`` or ``lammps``: that engine's tangential variant (cap rule,
        damping, lever arms, history rule; :func:`demdt.laws.tangential.tangential_constants`).
    tangential_damping : LIGGGHTS ``tangential_damping on/off``.
    tangential_stiffness_ratio : linear law k_t/k_n (default 2/7).
    geometry : ``fixed-normal`` (the normal stays x) or ``turning-normal`` (sphere pairs: the normal
        turns with the line of centres, as in the engines; walls keep theirs).
    backend : ``numba`` (the compiled kernel) or ``reference`` (slow pure Python, for tests).

    Head-on (every tangential velocity and spin 0) the tangential law is not stepped at all: the
    results are those of the head-on kernel, whatever the friction.
    """
    lawobj = get_law(law)
    integ = get_integrator(integrator)
    check_choice("dt_basis", dt_basis, DT_BASES)
    check_choice("backend", backend, ("numba", "reference"))
    if (dt is None) == (dt_fraction is None):
        raise DemdtInputError("dt", dt, "give exactly one of dt (s) or dt_fraction (of a contact time)")
    if initial_gap is not None and phase is not None:
        raise DemdtInputError("phase", phase, "give initial_gap or phase, not both")

    # ---- pairs (broadcast axis of Pair objects) -------------------------------------------------
    if pair is not None:
        pairs_in = np.empty(len(pair), dtype=object) if isinstance(pair, (list, tuple)) else np.empty((), dtype=object)
        if isinstance(pair, (list, tuple)):
            for i, p in enumerate(pair):
                pairs_in[i] = p
        else:
            pairs_in[()] = pair
        for p in pairs_in.flat:
            if not isinstance(p, Pair):
                raise DemdtInputError("pair", p, "expected a demdt.Pair or a list of them")
        radius_arr = np.zeros(())
        radius_b_arr = np.zeros(())
    else:
        mat = PAPER_STEEL if material is None else material
        if not isinstance(mat, Material):
            raise DemdtInputError("material", mat, "expected a demdt.Material")
        radius_arr = _as_checked("radius", radius, low=0.0)
        radius_b_arr = (radius_arr if radius_b is None or wall else
                        _as_checked("radius_b", radius_b, low=0.0))
        pairs_in = None

    vel = _as_checked("velocity", velocity, low=0.0)
    dt_in = _as_checked("dt", dt, low=0.0) if dt is not None else None
    frac_in = _as_checked("dt_fraction", dt_fraction, low=0.0) if dt_fraction is not None else None
    gap_in = _as_checked("initial_gap", initial_gap, low=0.0, low_open=False) if initial_gap is not None else np.zeros(())
    phase_in = _as_checked("phase", phase, low=0.0, low_open=False, high=1.0, high_open=True) if phase is not None else None
    cv_in = (_as_checked("characteristic_velocity", characteristic_velocity, low=0.0)
             if characteristic_velocity is not None else None)
    if stiffness is not None:
        _as_checked("stiffness", stiffness, low=0.0)
    caps_in = None
    if max_steps is not None:
        caps_in = _as_checked("max_steps", max_steps, low=1.0, low_open=False)
        if np.any(caps_in != np.floor(caps_in)) or np.any(caps_in > HARD_STEP_LIMIT):
            raise DemdtInputError("max_steps", max_steps, f"expected whole numbers in [1, {HARD_STEP_LIMIT:.0e}]")
    for flag, val in (("wall", wall), ("no_tension", no_tension), ("tangential_damping", tangential_damping)):
        if not isinstance(val, (bool, np.bool_)):
            raise DemdtInputError(flag, val, "expected True or False")
    check_choice("tangential_engine", tangential_engine, tangential.ENGINES)
    check_choice("geometry", geometry, GEOMETRIES)
    tv_in = _as_checked("tangential_velocity", tangential_velocity)
    angle_in = (_as_checked("impact_angle", impact_angle, low=0.0, low_open=False, high=90.0, high_open=True)
                if impact_angle is not None else None)
    if angle_in is not None and np.any(tv_in != 0.0):
        raise DemdtInputError("impact_angle", impact_angle, "give impact_angle or a nonzero tangential_velocity, "
                              "not both")
    mu_in = _as_checked("friction", friction, low=0.0, low_open=False) if friction is not None else None
    spin_a_in, spin_b_in = _as_checked("spin_a", spin_a), _as_checked("spin_b", spin_b)
    if tangential_stiffness_ratio is not None:
        check_real("tangential_stiffness_ratio", tangential_stiffness_ratio, low=0.0)

    arrays = [radius_arr, radius_b_arr, vel, gap_in, tv_in, spin_a_in, spin_b_in]
    arrays += [a for a in (dt_in, frac_in, phase_in, cv_in, caps_in, angle_in, mu_in) if a is not None]
    if pairs_in is not None:
        arrays.append(np.zeros(pairs_in.shape))
    try:
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
    except ValueError:
        raise DemdtInputError("velocity", np.shape(vel), "array inputs must broadcast to one shape") from None
    n = int(np.prod(shape)) if shape else 1

    def flat(a):
        return np.broadcast_to(a, shape).reshape(n)

    v, u = flat(vel), flat(tv_in)
    if angle_in is not None:  # velocity is the impact speed |V|
        theta = np.radians(flat(angle_in))
        v, u = v * np.cos(theta), v * np.sin(theta)
    cvs = flat(cv_in) if cv_in is not None else v  # liggghts rule: each case's own speed by default
    # unique pairs -> index per case
    if pairs_in is not None:
        if pairs_in.ndim == 0:  # one pair for every case
            pairs, pidx = [pairs_in[()]], np.zeros(n, np.int64)
        else:
            uniq: dict = {}
            pidx = np.fromiter((uniq.setdefault(id(p), (len(uniq), p))[0] for p in flat(pairs_in)), np.int64, n)
            pairs = [p for _, p in sorted(uniq.values(), key=lambda t: t[0])]
    else:
        if np.ndim(radius_arr) == 0 and np.ndim(radius_b_arr) == 0:  # one pair: skip the O(n log n) unique
            ukeys, pidx = np.array([[float(radius_arr), float(radius_b_arr)]]), np.zeros(n, np.int64)
        else:
            keys = np.stack([flat(radius_arr), flat(radius_b_arr)], axis=1)
            ukeys, pidx = np.unique(keys, axis=0, return_inverse=True)
            pidx = pidx.reshape(n)
        pairs = [Pair.sphere_wall(mat, ra, wall_material, restitution) if wall else
                 Pair.spheres(mat, ra, material_b, rb, restitution) for ra, rb in ukeys]

    # ---- law constants, once per unique pair (and characteristic speed if the law's depend on it) --
    if lawobj.speed_dependent_constants(stiffness, stiffness_rule):
        ckeys, cidx = np.unique(np.stack([pidx.astype(float), cvs], axis=1), axis=0, return_inverse=True)
        consts = [lawobj.constants(pairs[int(pi)], no_tension=no_tension, damping=damping,
                                   stiffness_rule=stiffness_rule, characteristic_velocity=cv) for pi, cv in ckeys]
        cidx = cidx.reshape(n)
        const_pairs = [pairs[int(pi)] for pi, _ in ckeys]
    else:
        consts = [lawobj.constants(p, no_tension=no_tension, damping=damping, stiffness=stiffness,
                                   stiffness_rule=stiffness_rule, characteristic_velocity=None) for p in pairs]
        cidx = pidx
        const_pairs = pairs
    kk = np.array([q.stiffness for q in consts])[cidx]
    cc = np.array([q.damping for q in consts])[cidx]

    def per_pair(attr):
        return np.array([getattr(p, attr) for p in pairs], dtype=float)[pidx]

    inv_ma, inv_mb, meff = per_pair("inverse_mass_a"), per_pair("inverse_mass_b"), per_pair("effective_mass")
    mass_a, mass_b = per_pair("mass_a"), per_pair("mass_b")
    is_wall = per_pair("is_wall").astype(bool)
    reach = np.where(is_wall, per_pair("radius_a"), per_pair("radius_a") + np.where(is_wall, 0.0, per_pair("radius_b")))
    smaller_radius = np.array([p.smaller_sphere()[1] for p in pairs])[pidx]
    e_target = per_pair("restitution")
    # expected contact duration (closed forms), for dt fractions, step caps and lane sorting
    t_contact = lawobj.contact_times(meff, consts, cidx, v)
    if frac_in is not None:
        dts = flat(frac_in) * _basis_time(dt_basis, lawobj.paper_dt_basis, pairs, pidx, t_contact, meff, v)
    else:
        dts = flat(dt_in)
    if not np.all(np.isfinite(dts) & (dts > 0)):
        raise DemdtInputError("dt", dts[~(np.isfinite(dts) & (dts > 0))][0], "resolved time step must be finite and > 0")
    gaps = flat(phase_in) * v * dts if phase_in is not None else flat(gap_in)
    # centre-of-mass frame (Pair.split_velocity, vectorised); a wall keeps v_b = 0
    with np.errstate(invalid="ignore"):
        share_a = np.where(is_wall, 1.0, mass_b / (mass_a + mass_b))
        share_b = np.where(is_wall, 0.0, mass_a / (mass_a + mass_b))
    va0 = v * share_a
    vb0 = -v * share_b
    expected = (gaps / v + t_contact) / dts
    if max_steps is None:
        if np.any(expected > HARD_STEP_LIMIT / 2):
            worst = float(np.max(expected))
            raise DemdtInputError("dt", float(dts[np.argmax(expected)]),
                                  f"needs ~{worst:.3g} steps per collision, more than half the hard cap of "
                                  f"{HARD_STEP_LIMIT:.0e}: use a larger dt (or a smaller initial gap)")
        caps = np.minimum(np.ceil(STEP_CAP_FACTOR * expected + 100.0), HARD_STEP_LIMIT).astype(np.int64)
    else:
        caps = flat(caps_in).astype(np.int64)
    xa0 = np.zeros(n)
    xb0 = reach + gaps

    # ---- tangential degrees of freedom (0 head-on) ------------------------------------------------
    mu = flat(mu_in) if mu_in is not None else per_pair("friction")
    wa0, wb0 = flat(spin_a_in), flat(spin_b_in)
    if np.any(is_wall & (wb0 != 0.0)):
        raise DemdtInputError("spin_b", float(wb0[np.argmax(is_wall & (wb0 != 0.0))]),
                              "must be 0 against a wall: walls do not rotate")
    radius_a = per_pair("radius_a")
    radius_b = np.where(is_wall, 0.0, per_pair("radius_b"))
    with np.errstate(divide="ignore"):
        inv_ia = 1.0 / tangential.sphere_inertia(mass_a, radius_a)
        inv_ib = np.where(is_wall, 0.0, 1.0 / tangential.sphere_inertia(mass_b, np.where(is_wall, 1.0, radius_b)))
    oblique = bool(np.any(u != 0.0) or np.any(wa0 != 0.0) or np.any(wb0 != 0.0))
    rows = _tangential_rows(const_pairs, consts, cidx, oblique, engine=tangential_engine,
                            tangential_damping_on=bool(tangential_damping), stiffness_ratio=tangential_stiffness_ratio)
    lanes = lane_inputs(inv_ma=inv_ma, inv_mb=inv_mb, k=kk, c=cc, dt=dts, reach=reach, xa0=xa0, xb0=xb0, va0=va0,
                        vb0=vb0, inv_ia=inv_ia, inv_ib=inv_ib, radius_a=radius_a, radius_b=radius_b, ua0=u * share_a,
                        ub0=-u * share_b, wa0=wa0, wb0=wb0, friction=mu, turning=geometry == "turning-normal", **rows)
    if _trace:
        return _trace_one(lawobj.code, integ.code, bool(no_tension), lanes, caps, is_wall)
    out = _run(backend, lawobj.code, integ.code, bool(no_tension), expected, lanes, caps, is_wall)
    e_sim, steps, csteps, t_end, max_ov, peak, peak_t, status, end = out
    ok = status == 0
    with np.errstate(invalid="ignore"):
        signed = signed_restitution_error(e_sim, e_target)     # the restitution metric's (demdt.metrics)
        duration = t_end - gaps / v

    def sh(a):
        return a.reshape(shape)

    def after(a):
        return sh(np.where(ok, a, np.nan))

    u_after, spin_a_after, spin_b_after = after(end[UA] - end[UB]), after(end[WA]), after(end[WB])
    oblique_fields = dict(
        normal_velocity_after=after(end[VA] - end[VB]), tangential_velocity_after=u_after, spin_a_after=spin_a_after,
        spin_b_after=spin_b_after, slip_velocity_before=sh(tangential.slip_velocity(u, wa0, wb0, radius_a, radius_b)),
        slip_velocity_after=tangential.slip_velocity(u_after, spin_a_after, spin_b_after, sh(radius_a), sh(radius_b)),
        max_tangential_force=sh(peak_t), tangential_velocity=sh(u), friction=sh(mu), spin_a=sh(wa0), spin_b=sh(wb0),
        tangential_engine=tangential_engine, geometry=geometry)
    return CollisionResults(sh(e_sim), sh(np.abs(signed)), sh(signed), sh(duration), sh(max_ov), sh(peak), sh(steps),
                            sh(csteps), sh(status), sh(dts), sh(v), sh(end[VA]), sh(end[VB]), sh(e_target), sh(kk),
                            sh(cc), sh(caps), sh(smaller_radius), lawobj.name, integ.name, bool(no_tension), damping,
                            shape, **oblique_fields)


def _tangential_rows(const_pairs, consts, cidx, oblique, **options) -> dict:
    """The lane-record rows of the tangential law per case (:func:`demdt.laws.tangential.tangential_constants`
    of each distinct constants set; 0 head-on, where the kernel does not read them). The options
    are checked on the first set head-on too, so that a bad one is refused either way."""
    def constants(k):
        try:
            return tangential.tangential_constants(const_pairs[k], consts[k], const_pairs[k].friction, **options)
        except DemdtInputError as err:
            raise err.renamed("tangential_stiffness_ratio") if err.parameter == "stiffness_ratio" else err from None

    first = constants(0)
    if not oblique:
        return {}
    tcs = [first] + [constants(k) for k in range(1, len(consts))]

    def row(attr):
        return np.array([getattr(q, attr) for q in tcs], dtype=float)[cidx]

    return dict(k_t=row("stiffness_coefficient"), c_t=row("damping_coefficient"), cap_rule=row("cap_rule"),
                lever_rule=row("lever_arm_rule"), history_rule=row("history_rule"))


def _as_checked(name, value, **kw):
    arr = check_array(name, value, **kw)
    return arr if np.ndim(value) else arr.reshape(())


def _basis_time(basis, paper_basis, pairs, pidx, t_contact, meff, v):
    """Per-case contact time (s) that a dt_fraction multiplies (see :data:`demdt.model.vocab.DT_BASES`);
    ``paper_basis`` is the law's (``rayleigh`` or ``eq17``)."""
    if basis == "rayleigh" or (basis == "paper" and paper_basis == "rayleigh"):
        return np.array([p.rayleigh_time for p in pairs])[pidx]
    if basis == "contact":
        return t_contact
    if basis == "hertz":
        k = np.array([hertz.hertz_coefficient(p.effective_youngs_modulus, p.effective_radius) for p in pairs])[pidx]
        return hertz.contact_time(meff, k, v)
    # paper + hertz: eq 17 as printed, with one sphere's mass and radius: the smaller sphere's
    from .advisor.rules import paper_eq17_time  # noqa: PLC0415 (demdt.advisor imports this module)

    out = np.empty(len(v))
    order = np.argsort(pidx, kind="stable")
    bounds = np.searchsorted(pidx[order], np.arange(len(pairs) + 1))
    for k, p in enumerate(pairs):
        sel = order[bounds[k]:bounds[k + 1]]
        out[sel] = paper_eq17_time(p, v[sel])
    return out


def _run(backend, law_code, integ_code, no_tension, expected, lanes, caps, is_wall):
    """(e, steps, contact steps, end of contact, max overlap, peak force, peak |F_t|, status, end state)
    per case. With a turning normal the wall cases run as a fixed-normal batch of their own."""
    n = lanes.params.shape[1]
    out_f, out_i, out_state = np.empty((NOUT_FLOAT, n)), np.empty((NOUT_INT, n), np.int64), np.empty((NINIT, n))
    caps = np.ascontiguousarray(caps, dtype=np.int64)
    if lanes.turning and np.any(is_wall):
        parts = [(np.flatnonzero(~is_wall), True), (np.flatnonzero(is_wall), False)]
    else:
        parts = [(None, lanes.turning)]
    for sel, turning in parts:
        if sel is None:
            args = (lanes.params, lanes.state0, caps, out_f, out_i, out_state)
        elif sel.size == 0:
            continue
        else:
            args = (np.ascontiguousarray(lanes.params[:, sel]), np.ascontiguousarray(lanes.state0[:, sel]), caps[sel],
                    np.empty((NOUT_FLOAT, sel.size)), np.empty((NOUT_INT, sel.size), np.int64),
                    np.empty((NINIT, sel.size)))
        if backend == "numba":
            from .kernels.batch import run_batch

            order = np.argsort(expected if sel is None else expected[sel], kind="stable").astype(np.int64)
            run_batch(law_code, integ_code, no_tension, lanes.oblique, order, *args, turning=turning)
        else:
            from .kernels.reference import run_reference

            run_reference(law_code, integ_code, no_tension, *args, turning=turning)
        if sel is not None:
            out_f[:, sel], out_i[:, sel], out_state[:, sel] = args[3], args[4], args[5]
    return (out_f[OUT_RESTITUTION], out_i[OUT_STEPS], out_i[OUT_CONTACT_STEPS], out_f[OUT_T_END],
            out_f[OUT_MAX_OVERLAP], out_f[OUT_PEAK_FORCE], out_f[OUT_PEAK_TANGENTIAL_FORCE], out_i[OUT_STATUS],
            out_state)


def trace(**kwargs) -> dict:
    """Overlap (m), force (N), velocities (m/s; x: velocity_a/b, y: tangential_velocity_a/b) and spins
    (rad/s) against time (s) for one collision.

    Same arguments as :func:`collide` (scalars). Diagnostics read the trace kernel, which uses
    the same force function and update formulas as the batch kernel (tested to agree).
    """
    return collide(**kwargs, _trace=True)


def _trace_one(law_code, integ_code, no_tension, lanes, caps, is_wall):
    from .kernels.trace import FIRST_STATE, FORCE, NCOLUMNS, OVERLAP_COL, TIME, run_trace

    if len(caps) != 1:
        raise DemdtInputError("velocity", len(caps), "a trace takes exactly one case")
    rows = int(min(caps[0], 2_000_000)) + 2
    out = np.empty((rows, NCOLUMNS))
    m = run_trace(law_code, integ_code, no_tension, bool(lanes.turning and not is_wall[0]),
                  np.ascontiguousarray(lanes.params[:, :1]), np.ascontiguousarray(lanes.state0[:, 0]), int(caps[0]),
                  out)
    cols = {"time": TIME, "overlap": OVERLAP_COL, "force": FORCE, "velocity_a": FIRST_STATE + VA,
            "velocity_b": FIRST_STATE + VB, "tangential_velocity_a": FIRST_STATE + UA,
            "tangential_velocity_b": FIRST_STATE + UB, "spin_a": FIRST_STATE + WA, "spin_b": FIRST_STATE + WB}
    return {k: out[:m, c].copy() for k, c in cols.items()}
