"""The paper's study re-run with demdt (Ghasemi, Mousavi & Banisi, 2014; ``shared/paper/paper_en.md``).

What is computed (all SI inside; the tables carry the unit in each column name):

* ``curves`` (paper figs 3, 4): alpha (eq 20, %) against C = dt / T for both laws, C from 1/2000 to
  1/5, with the paper's normalisation (``dt_basis="paper"``: Rayleigh time for linear, eq 17 for
  Hertz) and with each law's own contact time (``dt_basis="contact"``), for every integrator at
  contact phase 0 (the paper's set-up: contact starts at a step boundary) and the worst over phase.
* ``fits``: alpha = a C + b (the paper's form) and alpha = k C^p over a prefix of each curve
  (alpha <= ``FIT_MAX_ALPHA``), inverted into dt(alpha) exactly as eqs 22 and 23.
* ``dt_vs_radius``, ``dt_vs_speed``, ``ratio`` (paper figs 5, 6, 7): the dt for 5 % error, from
  :func:`demdt.recommend` at one speed and fixed phase 0 (or ``phase="worst"``), checked for
  narrow unsafe windows below the answer by a dense direct scan (see :func:`dt_for_error`).
* ``modulus``: 210 GPa against 2.1 MPa for both laws.
* ``stiffness_rules``: the linear law's dt with the LIGGGHTS stiffness rule at characteristic
  velocities 0.5 / 5 / 10 m/s against the Rayleigh rule used everywhere else.
* ``claims``: every number of the abstract and conclusions beside the paper's own formulas
  (:func:`demdt.advisor.rules.paper_eq22_dt`, :func:`demdt.advisor.rules.paper_eq23_dt`), our forward-Euler and
  our velocity-Verlet simulation, with verdicts (``REPRODUCED_TOLERANCE``).

The linear law needs a stiffness the paper never gives. ``stiffness_rule="rayleigh"`` (the K whose
contact time pi/omega_d equals the Rayleigh time) reproduces the paper's normalisation and is used
unless a row says otherwise. Damping from e by eq 10 (``damping="formula"``), tension allowed at the
end of contact (the paper's eqs 6 and 13 as written, LIGGGHTS' default).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..advisor import recommend, rules
from ..batch import collide
from ..laws import get_law
from ..model.materials import PAPER_STEEL, Material
from ..model.pair import Pair

# ------------------------------------------------------------------------------ study settings
BASE_RADIUS = 0.03          # m, the abstract's case
BASE_SPEED = 0.5            # m/s
TARGET_PERCENT = 5.0        # the paper's admissible error (alpha, %)
SOFT_MODULUS = 2.1e6        # Pa, the paper's reduced Young's modulus
C_RANGE = (1.0 / 2000.0, 1.0 / 5.0)
FIT_MAX_ALPHA = 40.0        # %: fits use the prefix of a curve up to the first alpha above this
FIT_ALTERNATIVE_MAX_ALPHA = (10.0, 20.0)
"""The paper does not state its fit range. Its intercepts (-0.3776, -0.3854) are what our forward-Euler
curves give when fitted up to alpha ~ 40 % (-0.36 linear, -0.43 Hertz); 10 % and 20 % show the spread."""
REAL_RADII = (0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10)
UPSCALED_RADII = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
SPEEDS = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 7.5, 10.0)
RADIUS_FIGURE_SPEEDS = (0.5, 5.0, 10.0)
SPEED_FIGURE_RADII = (0.03, 0.05, 0.10, 1.0)
LIGGGHTS_VELOCITIES = (0.5, 5.0, 10.0)
PHASES = 24                 # contact phases for the worst case (recommend's default)
REPRODUCED_TOLERANCE = 0.10  # a claim is "reproduced" when within 10 % of the printed value
LAWS = ("linear", "hertz-mindlin")
BASES = ("paper", "contact")


@dataclass(frozen=True)
class PaperLaw:
    """What the paper does with one of its two laws: ``equation`` its fitted dt(alpha) (eq 22 linear,
    eq 23 Hertz), ``time`` what it normalises dt by (T_R, eq 12; dT of eq 17), ``title`` the figures'
    name for it, ``paper_fit_text(sign, b, a, k, p)`` our fits inverted into dt(alpha) in the paper's
    normalisation, written as its equation is, and ``formula_dt(material, radius, velocity, error %)``
    that equation's dt (s, :mod:`demdt.advisor.rules`)."""

    equation: str
    time: str
    title: str
    paper_fit_text: object
    formula_dt: object


PAPER_LAWS = {
    "linear": PaperLaw(
        "eq 22", "T_R", "linear (T = T_R)",
        lambda sign, b, a, k, p: (f"dt = pi R sqrt(rho/G) (alpha {sign} {abs(b):.4f}) / ((0.1631 nu + 0.8766) {a:.2f})",
                                  f"dt = T_R (alpha / {k:.1f})^(1/{p:.4f})"),
        lambda m, r, v, e: rules.paper_eq22_dt(m, r, e)),
    "hertz-mindlin": PaperLaw(
        "eq 23", "dT_eq17", "Hertz-Mindlin (T = dT eq 17)",
        lambda sign, b, a, k, p: (f"dt = ((alpha {sign} {abs(b):.4f}) / {a / 2.9432:.3f}) (25 m^2 gamma / (64 V))^(1/5)",
                                  f"dt = T_eq17 (alpha / {k:.1f})^(1/{p:.4f})"),
        lambda m, r, v, e: rules.paper_eq23_dt(m, r, v, e)),
}
"""The paper's facts per law (its sections 2-3), keyed by demdt's law name (:data:`LAWS`)."""
FIGURE_LAWS = {"fig5": "linear", "fig6": "hertz-mindlin"}
"""The law of each of the paper's dt figures: fig 5 (dt for 5 % against the radius) is the linear law's,
fig 6 (against radius and speed) the Hertz law's."""
LINEAR_RULE = "rayleigh"

# dense prefix check of recommend's answer (see dt_for_error)
CHECK_LOW_FIXED, CHECK_RATIO_FIXED = 1.0 / 10.0, 1.001
CHECK_LOW_WORST, CHECK_RATIO_WORST = 1.0 / 2.0, 1.004
CHECK_BISECT = 1e-4

QUICK = dict(c_points=16, radii=(0.03, 0.05, 0.10, 0.2, 1.0), speeds=(0.5, 5.0, 10.0),
             speed_figure_radii=(0.03, 0.05, 1.0), radius_figure_speeds=(0.5, 5.0, 10.0),
             modulus_speeds=(0.5,), phases=12)
FULL = dict(c_points=72, radii=REAL_RADII + UPSCALED_RADII, speeds=SPEEDS,
            speed_figure_radii=SPEED_FIGURE_RADII, radius_figure_speeds=RADIUS_FIGURE_SPEEDS,
            modulus_speeds=(0.5, 5.0, 10.0), phases=PHASES)


@dataclass(frozen=True)
class Scheme:
    """An integrator and a contact-phase treatment: ``phase`` is "0" (the paper) or "worst"."""

    integrator: str
    phase: str

    @property
    def recommend_phase(self):
        return 0.0 if self.phase == "0" else "worst"

    @property
    def label(self) -> str:
        ph = "phase 0" if self.phase == "0" else "worst phase"
        return f"{self.integrator}, {ph}"


PAPER_SCHEME = Scheme("forward-euler", "0")
VERLET_SCHEME = Scheme("velocity-verlet", "0")
VERLET_WORST = Scheme("velocity-verlet", "worst")
SCHEMES = (PAPER_SCHEME, VERLET_SCHEME, Scheme("symplectic-euler", "0"),
           Scheme("forward-euler", "worst"), VERLET_WORST, Scheme("symplectic-euler", "worst"))
INTEGRATORS = ("forward-euler", "velocity-verlet", "symplectic-euler")


@dataclass
class PaperStudy:
    """The study's tables (pandas DataFrames, SI units, unit in each column name) and its settings."""

    curves: pd.DataFrame
    fits: pd.DataFrame
    dt_vs_radius: pd.DataFrame
    dt_vs_speed: pd.DataFrame
    ratio: pd.DataFrame
    modulus: pd.DataFrame
    claims: pd.DataFrame
    stiffness_rules: pd.DataFrame = field(default_factory=pd.DataFrame)
    settings: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    TABLES = ("curves", "fits", "dt_vs_radius", "dt_vs_speed", "ratio", "modulus", "claims", "stiffness_rules")

    def tables(self) -> dict:
        return {name: getattr(self, name) for name in self.TABLES}


def soft_material(material: Material = PAPER_STEEL, youngs_modulus: float = SOFT_MODULUS) -> Material:
    """The paper's material with a reduced Young's modulus (same rho, nu, e)."""
    return Material(material.density, youngs_modulus, material.poisson_ratio, material.restitution,
                    name=f"{material.name or 'material'}-E{youngs_modulus:g}")


# ------------------------------------------------------------------------------ time scales
def paper_time(pair: Pair, law: str, velocity: float) -> float:
    """The paper's normalising time (s): Rayleigh (eq 12) for linear, eq 17 (the smaller sphere's m, R) for Hertz."""
    if get_law(law).paper_dt_basis == "rayleigh":
        return pair.rayleigh_time
    return rules.paper_eq17_time(pair, velocity)


def contact_time(pair: Pair, law: str, velocity: float, stiffness_rule: str = LINEAR_RULE,
                 characteristic_velocity: float | None = None) -> float:
    """The law's own contact time (s): pi/omega_d (linear) or the exact elastic Hertz duration."""
    lawobj = get_law(law)
    cst = lawobj.constants(pair, stiffness_rule=stiffness_rule, characteristic_velocity=characteristic_velocity)
    return lawobj.contact_time(pair, cst, velocity)


def paper_formula_dt(material: Material, radius: float, law: str, velocity: float,
                     error_percent: float = TARGET_PERCENT) -> float:
    """dt (s) of the paper's eq 22 (linear) or eq 23 (Hertz), via :mod:`demdt.advisor.rules`."""
    return PAPER_LAWS[get_law(law).name].formula_dt(material, radius, velocity, error_percent)


# ------------------------------------------------------------------------------ figs 3 and 4
def alpha_curves(c_values=None, phases: int = PHASES, material: Material = PAPER_STEEL,
                 radius: float = BASE_RADIUS, velocity: float = BASE_SPEED) -> pd.DataFrame:
    """alpha (%) against C for both laws, both normalisations and every scheme (one collide per curve set).

    Also the linear law's forward-Euler phase-0 curve with the LIGGGHTS stiffness rule at each of
    ``LIGGGHTS_VELOCITIES`` (impact speed = characteristic velocity), against the Rayleigh time.
    """
    cs = np.geomspace(*C_RANGE, 72) if c_values is None else np.asarray(c_values, dtype=float)
    ph = np.arange(int(phases)) / int(phases)
    rows = []
    for law in LAWS:
        for basis in BASES:
            for integ in INTEGRATORS:
                res = collide(material, radius, velocity=velocity, dt_fraction=cs[:, None], dt_basis=basis,
                              law=law, stiffness_rule=LINEAR_RULE, integrator=integ, phase=ph[None, :])
                rows += _curve_rows(res, cs, law, basis, integ, LINEAR_RULE, math.nan)
    for vc in LIGGGHTS_VELOCITIES:
        res = collide(material, radius, velocity=vc, dt_fraction=cs[:, None], dt_basis="paper", law="linear",
                      stiffness_rule="liggghts", characteristic_velocity=vc, integrator="forward-euler",
                      phase=np.zeros((1, 1)))
        rows += [r for r in _curve_rows(res, cs, "linear", "paper", "forward-euler", "liggghts", vc)
                 if r["phase"] == "0"]
    return pd.DataFrame(rows)


def _curve_rows(res, cs, law, basis, integ, rule, vc):
    err = np.where(res.ok, res.error_percent, np.inf)
    worst = err.argmax(axis=1)
    out = []
    for i, c in enumerate(cs):
        for phase, j in (("0", 0), ("worst", int(worst[i]))):
            out.append(dict(law=law, basis=basis, integrator=integ, phase=phase, stiffness_rule=rule,
                            characteristic_velocity_m_s=vc, C=float(c), alpha_percent=float(err[i, j]),
                            signed_alpha_percent=float(res.signed_error_percent[i, j]),
                            binding_phase=float(j / err.shape[1]), contact_steps=int(res.contact_steps[i, j]),
                            status=str(res.status[i, j]) if np.ndim(res.status) else str(res.status),
                            dt_s=float(res.dt[i, j])))
    return out


# ------------------------------------------------------------------------------ fits (eqs 22, 23)
def fit_curve(c, alpha, max_alpha: float = FIT_MAX_ALPHA) -> dict:
    """Least-squares alpha = a C + b and log-space alpha = k C^p over the prefix alpha <= max_alpha.

    Returns coefficients, the C range used, RMS / max residuals (percentage points) and R^2.
    """
    c = np.asarray(c, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    over = np.nonzero(~(alpha <= max_alpha))[0]
    end = int(over[0]) if len(over) else len(c)
    c, alpha = c[:end], alpha[:end]
    out = dict(fit_max_alpha_percent=max_alpha, n_points=len(c), C_min=float(c.min()) if len(c) else math.nan,
               C_max=float(c.max()) if len(c) else math.nan)
    if len(c) < 3:
        return out | dict(a=math.nan, b=math.nan, k=math.nan, p=math.nan, rms_linear=math.nan,
                          rms_power=math.nan, max_residual_linear=math.nan, max_residual_power=math.nan,
                          r2_linear=math.nan, r2_power=math.nan, better="-")
    a, b = np.polyfit(c, alpha, 1)
    res_lin = alpha - (a * c + b)
    pos = alpha > 0
    if pos.sum() >= 3:
        p, logk = np.polyfit(np.log(c[pos]), np.log(alpha[pos]), 1)
        k = math.exp(logk)
        res_pow = alpha - k * c**p
    else:
        p = k = math.nan
        res_pow = np.full_like(alpha, np.nan)
    ss = float(np.sum((alpha - alpha.mean()) ** 2)) or math.nan
    rms_l = float(np.sqrt(np.mean(res_lin**2)))
    rms_p = float(np.sqrt(np.mean(res_pow**2)))
    return out | dict(a=float(a), b=float(b), k=float(k), p=float(p), rms_linear=rms_l, rms_power=rms_p,
                      max_residual_linear=float(np.max(np.abs(res_lin))),
                      max_residual_power=float(np.max(np.abs(res_pow))),
                      r2_linear=1.0 - float(np.sum(res_lin**2)) / ss, r2_power=1.0 - float(np.sum(res_pow**2)) / ss,
                      better="power" if rms_p < rms_l else "linear")


def _dt_formula(law, basis, a, b, k, p):
    """Our fits inverted into dt(alpha), written as eqs 22 / 23 are."""
    sign = "+" if -b >= 0 else "-"
    if basis == "paper":
        lin, pw = PAPER_LAWS[law].paper_fit_text(sign, b, a, k, p)
    else:
        lin = f"dt = t_c (alpha {sign} {abs(b):.4f}) / {a:.2f}"
        pw = f"dt = t_c (alpha / {k:.1f})^(1/{p:.4f})"
    return lin, pw


def fits_table(curves: pd.DataFrame, target: float = TARGET_PERCENT) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fits for every (law, basis, scheme) curve (Rayleigh rule), plus the paper's own eqs 22/23.

    Returns (fits, curves with fit columns): ``fit_linear_percent``/``fit_power_percent`` are our
    primary fits and ``fit_paper_percent`` the paper's eq 22/23 line; ``in_fit_range`` marks the prefix.
    """
    curves = curves.copy()
    for col in ("fit_linear_percent", "fit_power_percent", "fit_paper_percent"):
        curves[col] = np.nan
    curves["in_fit_range"] = False
    rows = []
    main = curves[curves.stiffness_rule == LINEAR_RULE]
    for (law, basis, integ, phase), g in main.groupby(["law", "basis", "integrator", "phase"], sort=False):
        g = g.sort_values("C")
        for mx in (FIT_MAX_ALPHA,) + (FIT_ALTERNATIVE_MAX_ALPHA if (integ, phase) == ("forward-euler", "0") else ()):
            f = fit_curve(g.C.values, g.alpha_percent.values, mx)
            lin, pw = _dt_formula(law, basis, f["a"], f["b"], f["k"], f["p"])
            c5_lin = (target - f["b"]) / f["a"]
            c5_pow = (target / f["k"]) ** (1.0 / f["p"]) if f["k"] == f["k"] else math.nan
            rows.append(dict(source="demdt", law=law, basis=basis, integrator=integ, phase=phase,
                             primary=mx == FIT_MAX_ALPHA, **f, dt_formula_linear=lin, dt_formula_power=pw,
                             C_at_target_linear_fit=c5_lin, C_at_target_power_fit=c5_pow))
            if mx == FIT_MAX_ALPHA:
                idx = g.index[: f["n_points"]]
                curves.loc[g.index, "fit_linear_percent"] = f["a"] * g.C.values + f["b"]
                curves.loc[g.index, "fit_power_percent"] = f["k"] * g.C.values ** f["p"]
                curves.loc[idx, "in_fit_range"] = True
    # the paper's own fits, scored against our forward-Euler phase-0 data over the same prefix
    ratio_eq17 = 2.0 ** -0.2  # eq 17 / exact Hertz duration for identical spheres (m, R of one sphere)
    paper_lines = [("linear", "paper", rules.EQ22_SLOPE, -rules.EQ22_INTERCEPT, "eq 22"),
                   ("linear", "contact", rules.EQ22_SLOPE, -rules.EQ22_INTERCEPT, "eq 22 (t_c = T_R: Rayleigh rule)"),
                   ("hertz-mindlin", "paper", rules.EQ23_SLOPE_PER_EQ17, -rules.EQ23_INTERCEPT, "eq 23"),
                   ("hertz-mindlin", "contact", rules.EQ23_SLOPE_PER_EQ17 / ratio_eq17, -rules.EQ23_INTERCEPT,
                    "eq 23 converted to C = dt/t_c (eq 17 = 0.8706 t_c)")]
    ours = {(r["law"], r["basis"]): r["a"] for r in rows if r["primary"] and r["integrator"] == "forward-euler"
            and r["phase"] == "0"}
    for law, basis, a, b, note in paper_lines:
        sel = (curves.law == law) & (curves.basis == basis) & (curves.integrator == "forward-euler") & \
              (curves.phase == "0") & (curves.stiffness_rule == LINEAR_RULE)
        g = curves[sel].sort_values("C")
        curves.loc[g.index, "fit_paper_percent"] = a * g.C.values + b
        f = fit_curve(g.C.values, g.alpha_percent.values, FIT_MAX_ALPHA)
        gi = g.iloc[: f["n_points"]]
        res = gi.alpha_percent.values - (a * gi.C.values + b)
        rows.append(dict(source=f"paper {note}", law=law, basis=basis, integrator="forward-euler", phase="0",
                         primary=True, fit_max_alpha_percent=FIT_MAX_ALPHA, n_points=len(gi), C_min=f["C_min"],
                         C_max=f["C_max"], a=a, b=b, k=math.nan, p=math.nan,
                         rms_linear=float(np.sqrt(np.mean(res**2))), rms_power=math.nan,
                         max_residual_linear=float(np.max(np.abs(res))), max_residual_power=math.nan,
                         r2_linear=math.nan, r2_power=math.nan, better="-",
                         dt_formula_linear=_dt_formula(law, basis, a, b, 1, 1)[0], dt_formula_power="",
                         C_at_target_linear_fit=(target - b) / a, C_at_target_power_fit=math.nan,
                         implied_contact_time_factor=ours[(law, basis)] / a))
    return pd.DataFrame(rows), curves


# ------------------------------------------------------------------------------ dt for 5 %
def dt_for_error(pair: Pair, law: str, scheme: Scheme, velocity: float, *, target_percent: float = TARGET_PERCENT,
                 stiffness_rule: str = LINEAR_RULE, characteristic_velocity: float | None = None,
                 phases: int = PHASES) -> dict:
    """dt (s) for ``target_percent`` error from :func:`demdt.recommend`, checked for prefix safety.

    ``recommend(pair, velocity=v, phase=0.0 or "worst", integrator, law, target_error, rules_table=False)``
    scans dt with ratio 1.05 and can step over an unsafe window narrower than that (alpha(dt) is a
    sawtooth for velocity Verlet at a fixed phase). The answer is therefore re-scanned densely
    (ratio 1.001 from a tenth of it at fixed phase; 1.004 from a half over ``phases`` phases) with
    one vectorised ``collide``; if some smaller dt reaches the target, the first crossing is
    bisected to 1e-4. ``dt_s`` is the checked value, ``dt_recommend_s`` recommend's own.
    """
    opts = dict(law=law, integrator=scheme.integrator, stiffness_rule=stiffness_rule,
                characteristic_velocity=characteristic_velocity)
    rec = recommend(pair, velocity=velocity, phase=scheme.recommend_phase, target_error=target_percent / 100.0,
                    rules_table=False, phases=phases, **opts)
    dt_rec = rec.dt_s
    if scheme.phase == "0":
        ph = np.zeros(1)
        grid = dt_rec * CHECK_RATIO_FIXED ** -np.arange(int(math.log(1 / CHECK_LOW_FIXED) / math.log(CHECK_RATIO_FIXED)))
    else:
        ph = np.arange(int(phases)) / int(phases)
        grid = dt_rec * CHECK_RATIO_WORST ** -np.arange(int(math.log(1 / CHECK_LOW_WORST) / math.log(CHECK_RATIO_WORST)))
    grid = grid[::-1]

    # identical spheres by material and radius: collide maps a broadcast ``pair=`` case by case in Python
    same = (not pair.is_wall and pair.material_a == pair.material_b and pair.radius_a == pair.radius_b
            and pair.restitution == pair.material_a.restitution)
    where = dict(material=pair.material_a, radius=pair.radius_a) if same else dict(pair=pair)

    def worst(dts):
        res = collide(velocity=velocity, dt=np.asarray(dts)[:, None], phase=ph[None, :], **where, **opts)
        return np.where(res.ok, res.error_percent, np.inf).max(axis=1)

    err = worst(grid)
    bad = np.nonzero(~(err < target_percent))[0]
    missed = bool(len(bad))
    dt, e_at = dt_rec, rec.predicted_error_percent
    if missed:
        i = int(bad[0])
        lo, hi = (grid[i - 1], grid[i]) if i > 0 else (grid[0] / 2.0, grid[0])
        while hi / lo - 1.0 > CHECK_BISECT:
            mid = math.sqrt(lo * hi)
            if worst([mid])[0] < target_percent:
                lo = mid
            else:
                hi = mid
        dt, e_at = lo, float(worst([lo])[0])
    t_paper = paper_time(pair, law, velocity)
    t_c = contact_time(pair, law, velocity, stiffness_rule, characteristic_velocity)
    return dict(dt_s=float(dt), dt_recommend_s=float(dt_rec), recommend_window_missed=missed,
                error_percent_at_dt=float(e_at), recommend_status=rec.status, C_paper=float(dt / t_paper),
                C_contact=float(dt / t_c), paper_time_s=t_paper, contact_time_s=t_c,
                rayleigh_time_s=pair.rayleigh_time)


class _DtCache:
    """dt_for_error memoised on (material, radius, law, scheme, speed, rule, characteristic speed)."""

    def __init__(self, phases):
        self.phases, self.store, self.calls = phases, {}, 0

    def get(self, material, radius, law, scheme, velocity, rule=LINEAR_RULE, cv=None):
        rule = rule if get_law(law).takes_stiffness else "hertz"
        key = (material, float(radius), law, scheme, float(velocity), rule, None if cv is None else float(cv))
        if key not in self.store:
            self.calls += 1
            pair = Pair.spheres(material, float(radius))
            r = dt_for_error(pair, law, scheme, float(velocity),
                             stiffness_rule=rule if get_law(law).takes_stiffness else LINEAR_RULE,
                             characteristic_velocity=cv, phases=self.phases)
            r.update(law=law, stiffness_rule=rule, characteristic_velocity_m_s=math.nan if cv is None else float(cv),
                     integrator=scheme.integrator, phase=scheme.phase, scheme=scheme.label, radius_m=float(radius),
                     size_class="real" if radius <= 0.1 + 1e-12 else "upscaled", velocity_m_s=float(velocity),
                     youngs_modulus_pa=material.youngs_modulus,
                     paper_formula_dt_s=paper_formula_dt(material, float(radius), law, float(velocity)))
            self.store[key] = r
        return self.store[key]


_COLUMNS = ["law", "stiffness_rule", "characteristic_velocity_m_s", "integrator", "phase", "scheme", "radius_m",
            "size_class", "velocity_m_s", "youngs_modulus_pa", "dt_s", "paper_formula_dt_s", "dt_recommend_s",
            "recommend_window_missed", "recommend_status", "error_percent_at_dt", "C_paper", "C_contact",
            "paper_time_s", "contact_time_s", "rayleigh_time_s"]


def _frame(rows):
    return pd.DataFrame(rows)[_COLUMNS]


# ------------------------------------------------------------------------------ the study
def paper(quick: bool = False, material: Material = PAPER_STEEL) -> PaperStudy:
    """Run the whole study (``quick``: coarse grids for tests, a few seconds). Returns a :class:`PaperStudy`."""
    cfg = QUICK if quick else FULL
    timings = {}
    t0 = time.perf_counter()
    cache = _DtCache(cfg["phases"])

    t = time.perf_counter()
    curves = alpha_curves(np.geomspace(*C_RANGE, cfg["c_points"]), cfg["phases"], material)
    fits, curves = fits_table(curves)
    timings["curves_and_fits_s"] = time.perf_counter() - t

    t = time.perf_counter()
    radius_rows, speed_rows = [], []
    for law in LAWS:
        for sch in SCHEMES:
            # with the Rayleigh-rule K, a law that takes a stiffness (linear) has a safe step that does not
            # depend on the speed (dt_vs_speed shows it): one speed
            speeds = (BASE_SPEED,) if get_law(law).takes_stiffness else cfg["radius_figure_speeds"]
            for r in cfg["radii"]:
                for v in speeds:
                    radius_rows.append(cache.get(material, r, law, sch, v))
            for r in cfg["speed_figure_radii"]:
                for v in cfg["speeds"]:
                    speed_rows.append(cache.get(material, r, law, sch, v))
    dt_vs_radius = _frame(radius_rows)
    dt_vs_speed = _frame(speed_rows)
    timings["dt_grids_s"] = time.perf_counter() - t

    t = time.perf_counter()
    ratio = _ratio_table(cache, material, cfg)
    modulus = _modulus_table(cache, material, cfg)
    stiff = _stiffness_table(cache, material)
    timings["ratio_modulus_stiffness_s"] = time.perf_counter() - t

    claims = claims_table(cache, material, fits)
    timings["total_s"] = time.perf_counter() - t0
    timings["dt_searches"] = cache.calls
    settings = _settings(material, cfg, quick)
    # attach the simulated C at 5 % (base case) to the fits
    c_sim = []
    for _, row in fits.iterrows():
        sch = Scheme(row.integrator, row.phase)
        d = cache.get(material, BASE_RADIUS, row.law, sch, BASE_SPEED)
        c_sim.append(d["C_paper"] if row.basis == "paper" else d["C_contact"])
    fits["C_at_target_simulated"] = c_sim
    return PaperStudy(curves, fits, dt_vs_radius, dt_vs_speed, ratio, modulus, claims, stiff, settings, timings)


def _ratio_table(cache, material, cfg):
    """dt(Hertz) / dt(linear) at equal radius, speed and scheme (fig 7), Rayleigh and LIGGGHTS rules."""
    rows = []
    for sch in SCHEMES:
        for r in cfg["speed_figure_radii"]:
            for v in cfg["speeds"]:
                h = cache.get(material, r, "hertz-mindlin", sch, v)
                for rule in ("rayleigh", "liggghts"):
                    if rule == "liggghts" and sch not in (PAPER_SCHEME, VERLET_SCHEME, VERLET_WORST):
                        continue
                    lin = cache.get(material, r, "linear", sch, v, rule, v if rule == "liggghts" else None)
                    rows.append(dict(integrator=sch.integrator, phase=sch.phase, scheme=sch.label,
                                     linear_stiffness_rule=rule if rule == "rayleigh" else "liggghts (V_char = V)",
                                     radius_m=r, velocity_m_s=v, dt_hertz_s=h["dt_s"], dt_linear_s=lin["dt_s"],
                                     ratio=h["dt_s"] / lin["dt_s"],
                                     ratio_paper_formula=h["paper_formula_dt_s"] / lin["paper_formula_dt_s"]))
    return pd.DataFrame(rows)


def _modulus_table(cache, material, cfg):
    """dt at 2.1 MPa over dt at 210 GPa (R = 3 cm) for both laws and every scheme."""
    soft = soft_material(material)
    rows = []
    for law, rule in (("linear", "rayleigh"), ("linear", "liggghts"), ("hertz-mindlin", "hertz")):
        for sch in SCHEMES:
            if rule == "liggghts" and sch not in (PAPER_SCHEME, VERLET_SCHEME, VERLET_WORST):
                continue
            for v in cfg["modulus_speeds"]:
                cv = v if rule == "liggghts" else None
                stiff = cache.get(material, BASE_RADIUS, law, sch, v, rule, cv)
                sft = cache.get(soft, BASE_RADIUS, law, sch, v, rule, cv)
                pair = Pair.spheres(soft, BASE_RADIUS)
                lawobj = get_law(law)
                cst = lawobj.constants(pair, stiffness_rule=rule if lawobj.takes_stiffness else None,
                                       characteristic_velocity=cv)
                overlap = lawobj.continuous(pair, cst, v).max_overlap
                rows.append(dict(law=law, stiffness_rule=rule if rule != "liggghts" else "liggghts (V_char = V)",
                                 integrator=sch.integrator, phase=sch.phase, scheme=sch.label, radius_m=BASE_RADIUS,
                                 velocity_m_s=v, youngs_modulus_stiff_pa=material.youngs_modulus,
                                 youngs_modulus_soft_pa=soft.youngs_modulus, dt_stiff_s=stiff["dt_s"],
                                 dt_soft_s=sft["dt_s"], ratio=sft["dt_s"] / stiff["dt_s"],
                                 ratio_paper_formula=sft["paper_formula_dt_s"] / stiff["paper_formula_dt_s"],
                                 soft_max_overlap_over_radius=overlap / BASE_RADIUS))
    return pd.DataFrame(rows)


def _stiffness_table(cache, material):
    """Linear law at R = 3 cm: Rayleigh rule against LIGGGHTS' rule at 0.5 / 5 / 10 m/s."""
    rows = []
    for sch in (PAPER_SCHEME, VERLET_SCHEME, VERLET_WORST):
        for rule, cv in [("rayleigh", None)] + [("liggghts", v) for v in LIGGGHTS_VELOCITIES]:
            v = BASE_SPEED if cv is None else cv
            lin = cache.get(material, BASE_RADIUS, "linear", sch, v, rule, cv)
            h = cache.get(material, BASE_RADIUS, "hertz-mindlin", sch, v)
            soft = cache.get(soft_material(material), BASE_RADIUS, "linear", sch, v, rule, cv)
            pair = Pair.spheres(material, BASE_RADIUS)
            k = get_law("linear").constants(pair, stiffness_rule=rule, characteristic_velocity=cv).stiffness
            rows.append(dict(integrator=sch.integrator, phase=sch.phase, scheme=sch.label, stiffness_rule=rule,
                             characteristic_velocity_m_s=math.nan if cv is None else cv, velocity_m_s=v,
                             radius_m=BASE_RADIUS, stiffness_n_per_m=k,
                             contact_time_over_rayleigh=lin["contact_time_s"] / lin["rayleigh_time_s"],
                             dt_linear_s=lin["dt_s"], dt_over_rayleigh=lin["C_paper"],
                             paper_eq22_dt_s=lin["paper_formula_dt_s"], dt_hertz_same_speed_s=h["dt_s"],
                             ratio_hertz_over_linear=h["dt_s"] / lin["dt_s"],
                             modulus_ratio_210GPa_to_2p1MPa=soft["dt_s"] / lin["dt_s"]))
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------ claims
def _verdict(value, printed):
    if not (value == value) or not math.isfinite(value):
        return "n/a"
    return "reproduced" if abs(value / printed - 1.0) <= REPRODUCED_TOLERANCE else "differs"


def _at_printed_precision(value, printed, decimals):
    return bool(value == value and round(value, decimals) == round(printed, decimals))


def claims_table(cache, material: Material = PAPER_STEEL, fits: pd.DataFrame | None = None) -> pd.DataFrame:
    """Every number of the abstract and conclusions: paper formula, our forward Euler, our velocity Verlet."""
    soft = soft_material(material)
    R0, V0 = BASE_RADIUS, BASE_SPEED

    def dt(law, sch, r=R0, v=V0, mat=material, rule=LINEAR_RULE, cv=None):
        return cache.get(mat, r, law, sch, v, rule, cv)["dt_s"]

    def formula(law, r=R0, v=V0, mat=material):
        return paper_formula_dt(mat, r, law, v)

    H, L = "hertz-mindlin", "linear"
    rows = []

    def add(cid, where, claim, printed, decimals, unit, f_formula, f_sim, f_lig=None, why=""):
        vals = dict(formula=f_formula(), fe=f_sim(PAPER_SCHEME), vv=f_sim(VERLET_SCHEME), vv_worst=f_sim(VERLET_WORST),
                    fe_liggghts=f_lig(PAPER_SCHEME) if f_lig else math.nan)
        rows.append(dict(id=cid, where=where, claim=claim, unit=unit, paper_value=printed,
                         paper_formula=vals["formula"], fe_sim=vals["fe"], vv_sim=vals["vv"], vv_worst_sim=vals["vv_worst"],
                         fe_sim_liggghts=vals["fe_liggghts"],
                         formula_at_printed_precision=_at_printed_precision(vals["formula"], printed, decimals),
                         verdict_formula=_verdict(vals["formula"], printed), verdict_fe=_verdict(vals["fe"], printed),
                         verdict_vv=_verdict(vals["vv"], printed), printed_decimals=decimals))

    us = 1e6
    add("dt_hertz_3cm", "abstract", "Hertz-Mindlin dt for 5 % at R = 3 cm, E = 210 GPa, V = 0.5 m/s", 2.3, 1, "us",
        lambda: formula(H) * us, lambda s: dt(H, s) * us)
    add("ratio_3cm_0.5", "abstract", "Hertz/linear dt 'about 12 times' (R = 3 cm, V = 0.5 m/s)", 12.0, 0, "x",
        lambda: formula(H) / formula(L), lambda s: dt(H, s) / dt(L, s),
        lambda s: dt(H, s) / dt(L, s, rule="liggghts", cv=V0))
    add("ratio_range_low", "sec 3-1, conclusions", "Hertz/linear 6-12x over 0.5-10 m/s: low end (V = 10 m/s, R = 3 cm)",
        6.0, 0, "x", lambda: formula(H, v=10.0) / formula(L, v=10.0), lambda s: dt(H, s, v=10.0) / dt(L, s, v=10.0),
        lambda s: dt(H, s, v=10.0) / dt(L, s, v=10.0, rule="liggghts", cv=10.0))
    add("ratio_range_high", "sec 3-1, conclusions", "Hertz/linear 6-12x over 0.5-10 m/s: high end (V = 0.5 m/s, R = 3 cm)",
        12.0, 0, "x", lambda: formula(H) / formula(L), lambda s: dt(H, s) / dt(L, s),
        lambda s: dt(H, s) / dt(L, s, rule="liggghts", cv=V0))
    add("ratio_5cm_5", "sec 3-1", "Hertz/linear 7.2x at R = 5 cm, V = 5 m/s", 7.2, 1, "x",
        lambda: formula(H, 0.05, 5.0) / formula(L, 0.05, 5.0), lambda s: dt(H, s, 0.05, 5.0) / dt(L, s, 0.05, 5.0),
        lambda s: dt(H, s, 0.05, 5.0) / dt(L, s, 0.05, 5.0, rule="liggghts", cv=5.0))
    add("upscale_5cm_1m_linear", "sec 3-1, conclusions", "dt x20 from R = 5 cm to 1 m, linear", 20.0, 0, "x",
        lambda: formula(L, 1.0) / formula(L, 0.05), lambda s: dt(L, s, 1.0) / dt(L, s, 0.05),
        lambda s: dt(L, s, 1.0, rule="liggghts", cv=V0) / dt(L, s, 0.05, rule="liggghts", cv=V0))
    add("upscale_5cm_1m_hertz", "sec 3-1, conclusions", "dt x20 from R = 5 cm to 1 m, Hertz-Mindlin (V = 0.5 m/s)",
        20.0, 0, "x", lambda: formula(H, 1.0) / formula(H, 0.05), lambda s: dt(H, s, 1.0) / dt(H, s, 0.05))
    add("upscale_3cm_1m_hertz", "abstract", "dt x33 from R = 3 cm to 1 m (Hertz-Mindlin, V = 0.5 m/s)", 33.0, 0, "x",
        lambda: formula(H, 1.0) / formula(H), lambda s: dt(H, s, 1.0) / dt(H, s))
    add("upscale_3cm_1m_linear", "abstract", "dt x33 from R = 3 cm to 1 m (linear)", 33.0, 0, "x",
        lambda: formula(L, 1.0) / formula(L), lambda s: dt(L, s, 1.0) / dt(L, s),
        lambda s: dt(L, s, 1.0, rule="liggghts", cv=V0) / dt(L, s, rule="liggghts", cv=V0))
    add("modulus_linear", "abstract, sec 3-2, conclusions", "dt x316 from E = 210 GPa to 2.1 MPa, linear (R = 3 cm)",
        316.0, 0, "x", lambda: formula(L, mat=soft) / formula(L), lambda s: dt(L, s, mat=soft) / dt(L, s),
        lambda s: dt(L, s, mat=soft, rule="liggghts", cv=V0) / dt(L, s, rule="liggghts", cv=V0))
    add("modulus_hertz", "abstract, sec 3-2, conclusions",
        "dt x100 from E = 210 GPa to 2.1 MPa, Hertz-Mindlin (R = 3 cm, V = 0.5 m/s)", 100.0, 0, "x",
        lambda: formula(H, mat=soft) / formula(H), lambda s: dt(H, s, mat=soft) / dt(H, s))

    def c_paper(law, s):
        return cache.get(material, R0, law, s, V0)["C_paper"]

    add("C5_linear", "eq 22 (implied)", "C = dt/T_R for 5 %, linear: (5 + 0.3776)/841.25", 0.00639, 5, "-",
        lambda: formula(L) / material.rayleigh_time(R0), lambda s: c_paper(L, s),
        lambda s: cache.get(material, R0, L, s, V0, "liggghts", V0)["C_paper"])
    add("C5_hertz", "eq 23 (implied)", "C = dt/T_eq17 for 5 %, Hertz: (5 + 0.3854)/418.08", 0.01288, 5, "-",
        lambda: formula(H) / paper_time(Pair.spheres(material, R0), H, V0), lambda s: c_paper(H, s))
    df = pd.DataFrame(rows)
    df["verdict"] = df["verdict_fe"]
    df["reason"] = [_reason(row, cache, material, fits) for _, row in df.iterrows()]
    return df


def _implied_factors(fits):
    """t_c(paper) / T of the paper's fits, given our forward-Euler slopes (None without a fits table)."""
    if fits is None or "implied_contact_time_factor" not in fits:
        return None, None
    f = fits[fits.source.str.startswith("paper") & (fits.basis == "contact")].set_index("law")
    return float(f.loc["linear", "implied_contact_time_factor"]), float(f.loc["hertz-mindlin", "implied_contact_time_factor"])


def _reason(row, cache, material, fits=None):
    """One sentence on why a claim differs with the paper's own method (forward Euler, phase 0)."""
    def c5(law, sch):
        return cache.get(material, BASE_RADIUS, law, sch, BASE_SPEED)["C_paper"]

    cl, ch = c5("linear", PAPER_SCHEME), c5("hertz-mindlin", PAPER_SCHEME)
    cvl, cvh = c5("linear", VERLET_SCHEME), c5("hertz-mindlin", VERLET_SCHEME)
    cl_p = (TARGET_PERCENT + rules.EQ22_INTERCEPT) / rules.EQ22_SLOPE
    ch_p = (TARGET_PERCENT + rules.EQ23_INTERCEPT) / rules.EQ23_SLOPE_PER_EQ17
    fl, fh = _implied_factors(fits)
    lin_t = f"its linear contact lasted about {fl:.2f} T_R" if fl else "its linear contact was shorter than T_R"
    hz_t = (f"its Hertz contact lasted about {fh:.2f} times the exact duration" if fh else
            "its Hertz contact lasted longer than the exact duration")
    if row.verdict_fe == "reproduced":
        if row.id.startswith(("upscale", "modulus")):
            return ("A pure scaling: alpha depends on dt/t_c only and t_c scales as the paper's formulas do, "
                    "so every integrator gives the same ratio" +
                    (" (with LIGGGHTS' stiffness rule the linear contact time scales as E^-2/5 instead: "
                     f"{row.fe_sim_liggghts:.0f}x)." if row.id == "modulus_linear" else "."))
        return "Within 10 % of the printed value."
    if row.id == "dt_hertz_3cm":
        return (f"Our forward Euler reaches 5 % at C = {ch:.4f} of eq 17, eq 23 at {ch_p:.4f}: eq 23's slope "
                f"matches ours only if {hz_t} (near 2^(2/5) = 1.32, e.g. one sphere's mass m in place of m*); "
                f"velocity Verlet, second order, allows {cvh / ch:.0f} times more.")
    if row.id.startswith("ratio"):
        return (f"The ratio is (C_H/C_L)(T_eq17/T_R): our forward Euler gives C_H/C_L = {ch / cl:.2f} against the "
                f"paper's {ch_p / cl_p:.2f} (so {lin_t} and {hz_t}); velocity Verlet's {cvh / cvl:.2f} lands near "
                f"it by coincidence, and with LIGGGHTS' linear stiffness the ratio is {row.fe_sim_liggghts:.2f}.")
    if row.id == "C5_linear":
        return (f"Eq 22's slope 841.25 against T_R matches our forward-Euler curve only if {lin_t} (near "
                "T_R/sqrt 2, e.g. K set from one sphere's mass); the paper states no stiffness.")
    if row.id == "C5_hertz":
        return (f"Eq 23's slope 418.08 against eq 17 matches our forward-Euler curve only if {hz_t}; "
                "the Hertz collision itself is fixed by E, nu, R and rho.")
    return "Outside 10 % of the printed value."


def _settings(material, cfg, quick):
    return dict(
        quick=quick, material=dict(name=material.name, density_kg_m3=material.density,
                                   youngs_modulus_pa=material.youngs_modulus, poisson_ratio=material.poisson_ratio,
                                   restitution=material.restitution),
        pair="two identical spheres, head-on, centre-of-mass frame (demdt.collide)",
        base_case=dict(radius_m=BASE_RADIUS, velocity_m_s=BASE_SPEED, target_error_percent=TARGET_PERCENT),
        c_range=C_RANGE, c_points=cfg["c_points"], phases=cfg["phases"], radii_m=list(cfg["radii"]),
        speeds_m_s=list(cfg["speeds"]), radius_figure_speeds_m_s=list(cfg["radius_figure_speeds"]),
        speed_figure_radii_m=list(cfg["speed_figure_radii"]), soft_modulus_pa=SOFT_MODULUS,
        linear_stiffness_rule=LINEAR_RULE, liggghts_velocities_m_s=list(LIGGGHTS_VELOCITIES),
        damping="formula (eq 10), tension allowed at the end of contact (no_tension=False)",
        schemes=[s.label for s in SCHEMES], fit_max_alpha_percent=FIT_MAX_ALPHA,
        fit_alternative_max_alpha_percent=list(FIT_ALTERNATIVE_MAX_ALPHA),
        reproduced_tolerance=REPRODUCED_TOLERANCE,
        recommend="demdt.recommend(pair, velocity=V, phase=0.0 | 'worst', integrator, law, target_error=0.05, "
                  f"rules_table=False, phases={cfg['phases']}) (its own scan, refinement and bisection: demdt.advisor)",
        prefix_check=(f"dense re-scan below recommend's answer: ratio {CHECK_RATIO_FIXED} from "
                      f"1/{1 / CHECK_LOW_FIXED:g} of it at fixed phase, {CHECK_RATIO_WORST} from "
                      f"1/{1 / CHECK_LOW_WORST:g} over {cfg['phases']} phases for the worst case; first crossing "
                      f"bisected to {CHECK_BISECT:g}"),
    )
