"""The facts a contact law carries (issue 9, section 1: no ``if law == ...`` outside ``laws/``).

Each attribute or method of the law objects is checked against its closed form or the engine
manual's fact; a source scan fails if a comparison of a law name comes back outside ``laws/``.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

from demdt import Material, Pair
from demdt.errors import DemdtInputError
from demdt.laws import ALIASES, LAWS, get_law, law_takes_stiffness
from demdt.laws.tangential import tangential_constants

SRC = Path(__file__).resolve().parents[1] / "src" / "demdt"
ALLOWED = ("laws",)
"""laws/ holds the facts; study/ selects the paper's two-law data by name (its DataFrame filters)."""
LAW_NAMES = set(LAWS) | set(ALIASES)

# identical spheres of a hand-written material: m* = m/2, R* = R/2, E* = E/(2(1 - nu^2)),
# G* = G/(2(2 - nu)) with G = E/(2(1 + nu)) (Johnson 1985; Mindlin 1949)
E, NU, RHO, R, REST = 70e9, 0.25, 2700.0, 0.004, 0.6
ALU = Material(RHO, E, NU, REST, name="alu")
M_STAR = 4.0 / 3.0 * math.pi * R**3 * RHO / 2.0
R_STAR = R / 2.0
E_STAR = E / (2.0 * (1.0 - NU**2))
G_STAR = E / (2.0 * (1.0 + NU)) / (2.0 * (2.0 - NU))
PAIR = Pair.spheres(ALU, R)
LINEAR, HERTZ = get_law("linear"), get_law("hertz-mindlin")


# -- the scan --------------------------------------------------------------------------------------
def law_name_comparisons(source: str) -> list[int]:
    """Lines of ``source`` that compare an expression naming a law (its text contains ``law``, or
    ``model``: a LIGGGHTS script's model field holds demdt's law name) with a law name or alias (``==``, ``!=``, ``in``, ``not in``; a name inside a tuple, list or set counts)."""
    def names(node):
        if isinstance(node, ast.Constant):
            return {node.value} if isinstance(node.value, str) else set()
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return set().union(*(names(e) for e in node.elts)) if node.elts else set()
        return set()

    lines = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Compare):
            continue
        operands = [node.left, *node.comparators]
        for op, left, right in zip(node.ops, operands, operands[1:]):
            if not isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)):
                continue
            for const, other in ((left, right), (right, left)):
                text = ast.unparse(other).lower()
                if names(const) & LAW_NAMES and ("law" in text or "model" in text):
                    lines.append(node.lineno)
    return sorted(set(lines))


def test_the_scan_finds_law_name_comparisons_and_only_those():
    assert law_name_comparisons('if law == "linear":\n    pass\n') == [1]
    assert law_name_comparisons('x = 1\ny = s.law != "hertz-mindlin"\n') == [2]
    assert law_name_comparisons('z = get_law(n).name in ("hooke", "x")\n') == [1]
    assert law_name_comparisons('ok = "hertz" == lawname\n') == [1]
    assert law_name_comparisons('a = run.model == "linear"\n') == [1]
    assert law_name_comparisons('a = kind == "linear"\nb = law == "rayleigh"\nc = law.takes_stiffness\n') == []


def test_no_law_name_comparison_outside_laws():
    found = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        if rel.parts[0] in ALLOWED:
            continue
        found += [f"{rel}:{line}" for line in law_name_comparisons(path.read_text())]
    assert not found, ("compare a law's facts (demdt.laws: takes_stiffness, tangential_stiffness_ratio, "
                       "liggghts_model, ...), not its name: " + ", ".join(found))


# -- the facts -------------------------------------------------------------------------------------
def test_takes_stiffness_linear_takes_k_hertz_forms_it_from_the_materials():
    """Linear: K is an input (explicit, or LIGGGHTS' hooke rule at a characteristic velocity);
    Hertz: k_H = 4/3 E* sqrt(R*) and no stiffness is accepted."""
    assert LINEAR.takes_stiffness and not HERTZ.takes_stiffness
    assert LINEAR.constants(PAIR, stiffness=3.5e6).stiffness == 3.5e6
    assert LINEAR.speed_dependent_constants(None, "liggghts")
    assert HERTZ.constants(PAIR).stiffness == pytest.approx(4.0 / 3.0 * E_STAR * math.sqrt(R_STAR), rel=1e-14)
    with pytest.raises(DemdtInputError, match="stiffness"):
        HERTZ.constants(PAIR, stiffness=3.5e6)


def test_tangential_stiffness_ratio_is_the_linear_default_and_none_for_mindlin():
    """Linear k_t = 2/7 K by default (issue 9; LIGGGHTS ``ktToKnUser on``); Mindlin takes k_t from G*, R*."""
    assert LINEAR.tangential_stiffness_ratio == 2.0 / 7.0 and HERTZ.tangential_stiffness_ratio is None
    normal = LINEAR.constants(PAIR, stiffness=3.5e6)
    t = tangential_constants(PAIR, normal, 0.3)
    assert t.stiffness_coefficient == LINEAR.tangential_stiffness_ratio * 3.5e6 and t.stiffness_exponent == 0.0


def test_liggghts_models_are_the_manual_names_the_script_reader_maps_back():
    """LIGGGHTS 3.8 manual: ``gran model hooke`` (k_n from ``characteristicVelocity``), ``hooke/stiffness``
    (``kn``, ``kt``, ``gamman_abs``, ``gammat_abs``), ``hertz``; demdt's reader of scripts maps the
    names back to the same law (:data:`demdt.liggghts.records.MODELS`, the aliases)."""
    from demdt.liggghts.records import MODELS

    assert (LINEAR.liggghts_model, LINEAR.liggghts_stiffness_model) == ("hooke", "hooke/stiffness")
    assert (HERTZ.liggghts_model, HERTZ.liggghts_stiffness_model) == ("hertz", None)
    for law in (LINEAR, HERTZ):
        assert get_law(MODELS[law.liggghts_model]) is law and get_law(law.liggghts_model) is law
        assert law.liggghts_model_for(False) == law.liggghts_model
    assert LINEAR.liggghts_model_for(True) == "hooke/stiffness"
    with pytest.raises(DemdtInputError, match="takes no stiffness"):
        HERTZ.liggghts_model_for(True)


def test_lammps_normal_keywords_give_the_pairs_own_constants():
    """LAMMPS ``pair_style granular`` manual: ``hooke k_n eta_n``; ``hertz/material E eta_n nu`` with
    E* = E/(2(1 - nu^2)) mixed from the one material (``mix_stiffnessE``): the coefficients must give
    back the pair's K and E*; eta_n is e with ``damping coeff_restitution``."""
    assert (LINEAR.lammps_normal, HERTZ.lammps_normal) == ("hooke", "hertz/material")
    assert LINEAR.lammps_normal_coefficients(PAIR, 3.5e6) == (3.5e6, REST)
    e_coeff, eta, nu = HERTZ.lammps_normal_coefficients(PAIR)
    assert e_coeff / (2.0 * (1.0 - nu**2)) == pytest.approx(E_STAR, rel=1e-15) and eta == REST
    with pytest.raises(DemdtInputError, match="stiffness"):
        LINEAR.lammps_normal_coefficients(PAIR)


def test_lammps_tangential_keywords_give_demdts_tangential_stiffness():
    """LAMMPS manual: ``tangential linear_history k_t`` is k_t itself; ``tangential mindlin k_t``
    multiplies k_t by the contact radius a = sqrt(R* delta), so k_t = 8 G*: at any overlap the
    engine's stiffness equals demdt's 8 G* sqrt(R* delta)."""
    assert (LINEAR.lammps_tangential, HERTZ.lammps_tangential) == ("linear_history", "mindlin")
    assert LINEAR.lammps_tangential_stiffness(PAIR, 3.5e6, 0.4) == 0.4 * 3.5e6
    kt = HERTZ.lammps_tangential_stiffness(PAIR)
    assert kt == pytest.approx(8.0 * G_STAR, rel=1e-14)
    t = tangential_constants(PAIR, HERTZ.constants(PAIR), 0.3, engine="lammps")
    delta = 3e-6
    assert kt * math.sqrt(R_STAR * delta) == pytest.approx(t.stiffness_coefficient * delta**t.stiffness_exponent,
                                                           rel=1e-14)
    with pytest.raises(DemdtInputError, match="ratio"):
        HERTZ.lammps_tangential_stiffness(PAIR, ratio=0.4)


def test_undamped_contact_time_closed_forms_and_the_continuous_collision():
    """Linear: pi sqrt(m*/K); Hertz: 2 sqrt(pi) Gamma(7/5)/Gamma(9/10) delta_max / v with
    delta_max = (5 m* v^2 / (4 k_H))^(2/5) (Johnson 1985), and equal to the dt -> 0 duration of an
    elastic collision (DOP853 solve at rtol 1e-12; 1e-8 covers its event location)."""
    v = 1.7
    assert LINEAR.undamped_contact_time(PAIR, v, 3.5e6) == pytest.approx(math.pi * math.sqrt(M_STAR / 3.5e6),
                                                                       rel=1e-14)
    k_h = 4.0 / 3.0 * E_STAR * math.sqrt(R_STAR)
    t_hertz = 2.0 * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9) * (
        5.0 * M_STAR * v * v / (4.0 * k_h)) ** 0.4 / v
    assert HERTZ.undamped_contact_time(PAIR, v) == pytest.approx(t_hertz, rel=1e-13)
    elastic = Pair.spheres(ALU, R, restitution=1.0)
    ref = HERTZ.continuous(elastic, HERTZ.constants(elastic), v).contact_duration
    assert HERTZ.undamped_contact_time(elastic, v) == pytest.approx(ref, rel=1e-8)
    with pytest.raises(DemdtInputError, match="stiffness"):
        LINEAR.undamped_contact_time(PAIR, v)


def test_estimate_contact_time_resolves_aliases():
    """``hooke`` is the linear law: the engines' step estimate must not fall back to Hertz's time."""
    from demdt.engines.base import estimate_contact_time

    assert estimate_contact_time(PAIR, "hooke", 1.0, 3.5e6) == estimate_contact_time(PAIR, "linear", 1.0, 3.5e6)


def test_static_stiffnesses_are_the_tangents_of_the_laws():
    """Hertz: k_n = dF_el/d(delta) of F_el = k_H delta^(3/2) (central difference, 1e-8 relative step:
    truncation ~1e-16, rounding ~1e-8) and Mindlin's k_t = 8 G* sqrt(R* delta); linear: (K, ratio K)."""
    delta = 2e-6
    constants = HERTZ.constants(PAIR)
    kn, kt = HERTZ.static_stiffnesses(PAIR, constants, delta)
    h = 1e-8 * delta
    k_h = constants.stiffness
    assert kn == pytest.approx((k_h * (delta + h) ** 1.5 - k_h * (delta - h) ** 1.5) / (2 * h), rel=1e-6)
    assert kt == pytest.approx(8.0 * G_STAR * math.sqrt(R_STAR * delta), rel=1e-14)
    assert LINEAR.static_stiffnesses(PAIR, LINEAR.constants(PAIR, stiffness=3.5e6), delta) == (3.5e6, 1e6)
    assert LINEAR.static_stiffnesses(PAIR, LINEAR.constants(PAIR, stiffness=3.5e6), delta, 0.5) == (3.5e6, 1.75e6)
    with pytest.raises(DemdtInputError, match="tangential_ratio"):
        HERTZ.static_stiffnesses(PAIR, constants, delta, 0.5)


def test_setups_write_what_the_law_takes():
    """LIGGGHTS writes ``characteristicVelocity`` exactly when the law takes a stiffness and none is given
    (``model hooke``), ``kn``/``gamman_abs`` with a given K (``hooke/stiffness``, gamma = C = 2 zeta sqrt(m* K)),
    neither for Hertz; LAMMPS' coefficients are the law's."""
    from demdt.engines import get_engine
    from demdt.engines.base import make_setup

    lig, lmp = get_engine("liggghts"), get_engine("lammps")
    rule, given, hz = (make_setup(PAIR, "linear", 1.0, 1e-7), make_setup(PAIR, "linear", 1.0, 1e-7, stiffness=3.5e6),
                       make_setup(PAIR, "hertz-mindlin", 1.0, 1e-7))
    assert (rule.uses_characteristic_velocity, given.uses_characteristic_velocity, hz.uses_characteristic_velocity) \
        == (True, False, False)
    assert ["characteristicVelocity" in lig.script(s) for s in (rule, given, hz)] == [True, False, False]
    assert ["gamman_abs" in lig.script(s) for s in (rule, given, hz)] == [False, True, False]
    assert given.damping == pytest.approx(2.0 * given.damping_ratio * math.sqrt(M_STAR * 3.5e6), rel=1e-14)
    assert "pair_style gran model hooke/stiffness " in lig.script(given)
    assert lmp.model_args(given).startswith(f"hooke {3.5e6!r} {REST!r} ")
    assert lmp.model_args(hz).startswith(f"hertz/material {2.0 * PAIR.effective_youngs_modulus!r} {REST!r} 0.0 ")


def test_law_takes_stiffness_by_name_is_false_for_what_is_not_a_law():
    assert law_takes_stiffness("linear") and law_takes_stiffness("hooke")
    assert not law_takes_stiffness("hertz-mindlin") and not law_takes_stiffness("hertz")
    for not_a_law in ("hertz/stiffness", None, "", 3):
        assert not law_takes_stiffness(not_a_law)
