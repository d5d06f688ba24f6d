"""The registry of built-in verify cases and the CaseRun record."""

import pytest

from demdt.errors import DemdtInputError
from demdt.verify import cases
from demdt.verify.case import CASE_STATUSES, CaseRun, failed_run
from demdt.verify.drum import DrumCase


def test_drum_is_registered_with_the_contract():
    assert "drum" in cases.case_names()
    assert cases.case_class("drum") is DrumCase
    case = cases.get_case("drum", n_balls=10)
    assert case.n_particles == 10 and set(case.observables) == {"torque", "ke_trans", "ke_rot", "impact_rate",
                                                               "impact_energy", "impact_e90", "impact_e99",
                                                               "impact_fraction"}
    lo, hi = case.speed_range()
    assert lo == pytest.approx(hi / 10) and 0 < case.default_time(True) < case.default_time(False)
    (ball_ball, ball_wall) = case.contacts().contacts
    assert ball_ball.kind == "sphere-sphere" and ball_wall.kind == "sphere-wall"
    assert ball_ball.pair.restitution == case.pair_restitution and ball_wall.pair.friction == case.pair_friction


def test_unknown_case_lists_the_names():
    with pytest.raises(DemdtInputError, match="valid cases are (bed, )?drum") as err:
        cases.case_class("drumm")
    assert "did you mean" in str(err.value)


def test_a_second_case_under_the_same_name_is_refused():
    class Other:
        name = "drum"
    with pytest.raises(TypeError, match="two verify cases named 'drum'"):
        cases.register(Other)
    class Nameless:
        pass
    with pytest.raises(TypeError, match="needs a ClassVar 'name'"):
        cases.register(Nameless)
    assert cases.case_class("drum") is DrumCase


def test_case_run_status_is_one_of_the_vocabulary():
    assert failed_run(1e-6, "timed-out", "late").status in CASE_STATUSES
    with pytest.raises(ValueError, match="is not one of"):
        CaseRun(1e-6, "exploded", "", 0, 1.0)
