"""The packing cap of ``demdt recommend --packing`` (issue 10, section 2; docs/packing.md).

A recommendation covers binary collisions; a body held in a packed bed by Z enduring contacts is
stiffer, and its tangential springs add a rotational mode, so the bed's velocity-Verlet limit is
lower than the collision's. With a :class:`PackingLoad` the recommendation is capped at that limit:

* the static overlap delta of a contact is given (``static_overlap``), or estimated from the weight of
  a bed of depth H (``packing_depth``): the vertical stress at the bottom, sigma = phi rho g H, taken as
  the mean stress p of the packing, and p = Z phi f / (4 pi R^2) for equal spheres (the mean
  contact force f from the stress of a packing, sigma_ij = (1/V) sum_c f_i l_j with branch length 2R;
  Rothenburg & Bathurst 1989), so f = 4 pi R^2 rho g H / Z (phi cancels), and Hertz gives
  delta = (f_c / k_H)^(2/3) at f_c = :data:`PEAK_FORCE_FACTOR` x f. Contact forces in a static
  packing spread around their mean with an exponential tail, P(f) ~ exp(-1.5 f / <f>) (Radjai, Jean,
  Moreau & Roux, PRL 77 (1996) 274; Mueth, Jaeger & Nagel, PRE 57 (1998) 3164), so about 1 % of the
  contacts carry more than 3 <f>: the critical body is one of the stiffest, not an average one (the
  stiffness goes as f^(1/3), the step as f^(-1/6)). No Janssen reduction: wall friction carries part
  of the weight in a silo, so this overlap is an upper bound there (conservative: a larger overlap
  is a stiffer contact). A given ``static_overlap`` is taken as it is: give the largest, not the mean;
* each body (the smaller sphere of each sphere-sphere pair) has ``coordination`` Z such contacts with
  isotropic normals: K = Z/3 (k_n + 2 k_t), K_r = 2Z/3 k_t R^2
  (:func:`demdt.verify.packing.isotropic_body_steps`, exact for simple cubic Z = 6 and FCC Z = 12),
  Hertz-Mindlin k_n, k_t at delta (:func:`demdt.verify.packing.hertz_mindlin_stiffness`) and the
  pair's own damping ratio; the limit is the smaller of the translational and rotational steps.
  Default Z = 6 (:data:`DEFAULT_COORDINATION`): the mean of a dense random packing of frictional
  spheres is 4-6. docs/packing.md compares this estimate, the estimate from the real contact network
  and the critical step measured in LIGGGHTS for the pressed bed of :mod:`demdt.verify.bed`.

:func:`apply_packing_cap` adds the limit (kind ``packing-stability``) to a
:class:`demdt.advisor.result.Recommendation` and, where it is below the step, caps the step there,
names it as binding and re-simulates the error at the capped step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from ..errors import DemdtInputError
from ..laws import hertz
from .result import Binding, Limit

DEFAULT_COORDINATION = 6.0
"""Contacts per body when none is given: a dense random packing of frictional spheres (4-6)."""
MAX_COORDINATION = 30.0
"""The largest coordination accepted (12 for equal spheres; more for a small sphere among large ones)."""
PEAK_FORCE_FACTOR = 3.0
"""The contact force of the critical body, in mean contact forces (module doc)."""
KIND = "packing-stability"
"""The :class:`~demdt.advisor.result.Limit` kind and binding metric of the cap."""


@dataclass(frozen=True)
class PackingLoad:
    """The static state of the packing (SI): ``packing_depth`` (m) or ``static_overlap`` (m), one of
    them, and ``coordination`` (contacts per body, in (0, 30]). Build with :meth:`from_values`."""

    packing_depth: float | None
    static_overlap: float | None
    coordination: float

    @classmethod
    def from_values(cls, packing_depth: Any = None, static_overlap: Any = None,
                    coordination: Any = None) -> "PackingLoad | None":
        """A load from values in SI or text with units (``"0.5 m"``, ``"2 um"``); None when none is given.
        Errors name ``packing_depth``, ``static_overlap`` or ``coordination``."""
        from ..units import parse_quantity

        if packing_depth is None and static_overlap is None:
            if coordination is not None:
                raise DemdtInputError("coordination", coordination, "needs a bed depth or a static overlap as "
                                      "well (--packing or --static-overlap; [run] packing_depth or static_overlap)")
            return None
        if packing_depth is not None and static_overlap is not None:
            raise DemdtInputError("static_overlap", static_overlap, "give a bed depth or a static overlap, not both")
        depth = overlap = None
        if packing_depth is not None:
            depth = parse_quantity(packing_depth, "m", name="packing_depth")
            if not depth > 0.0:
                raise DemdtInputError("packing_depth", packing_depth, "must be a depth > 0 m, e.g. 0.5m")
        if static_overlap is not None:
            overlap = parse_quantity(static_overlap, "m", name="static_overlap")
            if not overlap > 0.0:
                raise DemdtInputError("static_overlap", static_overlap, "must be an overlap > 0 m, e.g. 2um")
        z = DEFAULT_COORDINATION if coordination is None else parse_quantity(coordination, "1", name="coordination")
        if not 0.0 < z <= MAX_COORDINATION:
            raise DemdtInputError("coordination", coordination, f"must lie in (0, {MAX_COORDINATION:g}], e.g. 6")
        return cls(depth, overlap, float(z))

    def describe(self) -> str:
        where = (f"static overlap {self.static_overlap:.3g} m" if self.static_overlap is not None
                 else f"static overlap from the weight of a {self.packing_depth:.3g} m deep bed")
        return f"coordination {self.coordination:g}, {where}"


@dataclass(frozen=True)
class PackingBody:
    """The estimate for one pair: the body's step (s), its binding mode, the overlap (m), the contact
    force f_c (N, PEAK_FORCE_FACTOR x the mean; NaN when the overlap was given) and the contact stiffnesses k_n, k_t (N/m)."""

    step: float
    mode: str
    overlap: float
    force: float
    normal_stiffness: float
    tangential_stiffness: float


def body_estimate(pair, damping_ratio: float, load: PackingLoad) -> PackingBody:
    """The packing step of the smaller sphere of a sphere-sphere ``pair`` under ``load`` (module doc)."""
    from ..verify.drum import GRAVITY
    from ..verify.packing import hertz_mindlin_stiffness, isotropic_body_steps

    material, radius = pair.smaller_sphere()
    mass = material.sphere_mass(radius)
    k_h = hertz.hertz_coefficient(pair.effective_youngs_modulus, pair.effective_radius)
    if load.static_overlap is not None:
        delta, force = load.static_overlap, math.nan
    else:
        mean = 4.0 * math.pi * radius**2 * material.density * GRAVITY * load.packing_depth / load.coordination
        force = PEAK_FORCE_FACTOR * mean
        delta = (force / k_h) ** (2.0 / 3.0)
    kn, kt = hertz_mindlin_stiffness(pair, delta)
    dt_t, dt_r = isotropic_body_steps(kn, kt, mass, radius, load.coordination, damping_ratio)
    return PackingBody(min(dt_t, dt_r), "translation" if dt_t <= dt_r else "rotation", delta, force, kn, kt)


def apply_packing_cap(rec, load: PackingLoad, evaluators, which):
    """``rec`` with the packing limit added and, where it binds, the step capped (module doc).

    evaluators : the distinct pairs' evaluators of :func:`demdt.advisor.search.recommend` (``pair``,
    ``law``, ``constants.damping_ratio``, ``robust_error(dt)``); which[i] : the distinct pair of row i."""
    if any(ev.law.tangential_stiffness_ratio is not None for ev in evaluators):  # k_t a chosen multiple of k_n
        raise DemdtInputError("packing", load.describe(), "the packing cap takes the Hertz-Mindlin law only "
                              "(the linear law's tangential stiffness is not modelled yet)")
    bodies = {k: body_estimate(ev.pair, ev.constants.damping_ratio, load)
              for k, ev in enumerate(evaluators) if not ev.pair.is_wall}
    if not bodies:
        raise DemdtInputError("packing", load.describe(), "needs at least one sphere-sphere contact")
    k_min = min(bodies, key=lambda k: bodies[k].step)
    body = bodies[k_min]
    row = which.index(k_min)
    label = rec.pairs[row].pair
    note = (f"velocity-Verlet limit of a body with {load.describe()}: delta = {body.overlap:.3g} m, "
            f"k_n = {body.normal_stiffness:.3g} N/m, k_t = {body.tangential_stiffness:.3g} N/m, "
            f"{body.mode} binds")
    binds = rec.status == "ok" and body.step < rec.dt_s
    limit = Limit(KIND, KIND, body.step, row, label, binds, note)
    if not binds:
        return replace(rec, limits=rec.limits + (limit,))
    dt = body.step * (1.0 - 1e-6)
    scale = dt / rec.dt_s
    error = max(ev.robust_error(dt)[0] for ev in evaluators)
    v_hi = rec.velocity_range_m_s[1]
    return replace(
        rec, dt_s=dt, predicted_error_percent=error,
        message=rec.message + f"; capped at the packing's stability limit {body.step:.3g} s ({load.describe()}; "
                              f"{body.mode} binds)",
        binding=Binding(row, label, v_hi, 0.0, KIND),
        limits=tuple(replace(lim, binds=False) for lim in rec.limits) + (limit,),
        fraction_of_rayleigh=rec.fraction_of_rayleigh * scale, fraction_of_contact_time=rec.fraction_of_contact_time * scale,
        fraction_of_hertz_time=rec.fraction_of_hertz_time * scale,
        fraction_of_paper_eq17_time=rec.fraction_of_paper_eq17_time * scale, steps_per_simulated_second=1.0 / dt,
        rules=[replace(r, ratio_to_recommended=r.dt_s / dt) for r in rec.rules])
