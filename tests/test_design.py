import math

import pytest

from handsynth import HandDesign, JointLimits, ManipulationParams, ModelOptions, ParameterError


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"l": 1.2}, "l = 1.2 is outside the allowed range (0, 1)"),
        ({"l": 0.0}, "l = 0 is outside the allowed range (0, 1)"),
        ({"Pr": -1.0}, "Pr = -1 is outside the allowed range (0, inf)"),
        ({"Or": float("nan")}, "Or = nan is outside"),
        ({"Pr": 1.0, "Or": 3.5}, "Or = 3.5 is outside the allowed range (0, 3)"),
        ({"alpha": math.pi}, "alpha = 3.14159 is outside the allowed range (0, 3.14159)"),
        ({"beta": float("inf")}, "beta = inf is outside"),
        ({"alpha": "abc"}, "alpha = 'abc' is not a number"),
    ],
)
def test_bad_design_names_parameter_value_and_range(kwargs, needle):
    with pytest.raises(ParameterError) as err:
        HandDesign(**kwargs)
    assert needle in str(err.value)


def test_object_wider_than_palm_is_allowed():
    d = HandDesign(Pr=1.0, Or=1.5)
    assert d.ro > d.rp


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"Kr": -0.5}, "Kr = -0.5"),
        ({"Tr": 0.0}, "Tr = 0"),
        ({"k2": float("nan")}, "k2 = nan"),
        ({"mu": -1}, "mu = -1"),
    ],
)
def test_bad_params(kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        ManipulationParams(**kwargs)


def test_design_is_immutable_and_derived_values():
    d = HandDesign(Pr=1.5, l=0.4, Or=0.3)
    with pytest.raises(AttributeError):
        d.l = 0.5  # type: ignore[misc]
    assert d.d == pytest.approx(0.6)
    assert d.DPr == pytest.approx(1.5)
    assert (d.rp, d.ro) == (0.75, 0.15)


def test_joint_limit_presets():
    paper, stated = JointLimits.preset("paper"), JointLimits.preset("stated")
    assert paper.theta2 == (-math.pi / 2, math.pi / 2)
    assert paper.theta3 == (0.0, math.pi)
    assert stated.theta2 == stated.theta3 == (0.0, math.pi / 2)
    with pytest.raises(ParameterError, match="allowed: paper, stated"):
        JointLimits.preset("loose")
    with pytest.raises(ParameterError, match="lo <= hi"):
        JointLimits(theta2=(1.0, 0.0))


def test_options_validation():
    assert ModelOptions().contact_angle == pytest.approx(2 * math.pi / 3)
    with pytest.raises(ParameterError, match="theta1_mode"):
        ModelOptions(theta1_mode="sideways")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="contact_angle"):
        ModelOptions(contact_angle=4.0)
