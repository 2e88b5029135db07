import math

import numpy as np
import pytest

from handsynth import (
    BOUNDS,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
    get_grid,
    workspace,
)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"l": 1.2}, "l = 1.2 is outside the allowed range [0.01, 0.99]"),
        ({"l": 0.0}, "l = 0 is outside the allowed range [0.01, 0.99]"),
        ({"l": 1e-300}, "l = 1e-300 is outside"),
        ({"Pr": -1.0}, "Pr = -1 is outside the allowed range [0.01, 100]"),
        ({"Or": float("nan")}, "Or = nan is outside"),
        ({"Pr": 1.0, "Or": 3.5}, "Or = 3.5 is outside the allowed range [0.01, 3)"),
        ({"alpha": math.pi}, "alpha = 3.14159 is outside the allowed range (0, 3.14159)"),
        ({"beta": float("inf")}, "beta = inf is outside"),
        ({"alpha": "abc"}, "alpha = 'abc' is not a number"),
        ({"alpha": "1.0"}, "alpha = '1.0' is not a number (got str)"),
        ({"Pr": True}, "Pr = True is not a number (got bool)"),
        ({"Pr": None}, "Pr = None is not a number (got NoneType)"),
        ({"l": {"a": 1}}, "l = {'a': 1} is not a number (got dict)"),
    ],
)
def test_bad_design_names_parameter_value_and_range(kwargs, needle):
    with pytest.raises(ParameterError) as err:
        HandDesign(**kwargs)
    assert needle in str(err.value)


def test_numpy_scalars_are_numbers():
    d = HandDesign(Pr=np.float64(1.25), l=np.float32(0.5), Or=np.int64(1))
    assert isinstance(d.Pr, float) and d.Or == 1.0


def test_object_wider_than_palm_is_allowed():
    d = HandDesign(Pr=1.0, Or=1.5)
    assert d.ro > d.rp


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"Kr": -0.5}, "Kr = -0.5"),
        ({"Tr": 0.0}, r"Tr = 0 is outside the allowed range \[0.001, 1000\]"),
        ({"k2": float("nan")}, "k2 = nan"),
        ({"k2": 1e-160}, r"k2 = 1e-160 is outside the allowed range \[1e-09, 1e\+09\]"),
        ({"k2": 1e160}, "k2 = 1e\\+160 is outside"),
        ({"Kr": 1e308}, "Kr = 1e\\+308 is outside the allowed range \\[0, 1e\\+06\\]"),
        ({"mu": -1}, "mu = -1"),
        ({"mu": False}, "mu = False is not a number"),
    ],
)
def test_bad_params(kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        ManipulationParams(**kwargs)


def test_every_bound_is_enforced_at_both_ends():
    """Each range of BOUNDS admits its ends (where closed) and refuses just past them."""
    from handsynth.model.stability import check_servo_stiffness

    design_keys = {"Pr", "l", "Or", "alpha", "beta"}
    for name, b in BOUNDS.items():
        make = HandDesign if name in design_keys else ManipulationParams
        if name == "kp":  # the servo stiffness: not a ManipulationParams, checked where it is given

            def make(kp, **_):
                return check_servo_stiffness(kp, name="kp")

        extra = {"Pr": 100.0} if name == "Or" else {}
        for end, is_open, past in ((b.lo, b.lo_open, b.lo - max(abs(b.lo), 1) * 1e-6),
                                   (b.hi, b.hi_open, b.hi + abs(b.hi) * 1e-6)):  # fmt: skip
            if not is_open:
                make(**{name: end}, **extra)
            with pytest.raises(ParameterError, match=name):
                make(**{name: past}, **extra)


@pytest.mark.parametrize("engine", ["fast", "numpy"])
def test_k2_at_its_bounds_changes_torques_not_the_workspace(engine):
    """eq. (13): forces and torques are linear in k2, the workspace is not affected. Both
    engines decide with the normalized stiffness, so even k2 at the ends of its range
    gives the same poses, and the torques scale exactly."""
    grid = get_grid("coarse")
    ref = workspace(params=ManipulationParams(k2=1.0), grid=grid, engine=engine)
    for k2 in (BOUNDS["k2"].lo, 0.5, BOUNDS["k2"].hi):
        res = workspace(params=ManipulationParams(k2=k2), grid=grid, engine=engine)
        assert res.counts() == ref.counts()
        assert np.array_equal(res.under, ref.under)
        solved = ~np.isnan(ref.torque)
        assert np.allclose(res.torque[solved], k2 * ref.torque[solved], rtol=1e-12)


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
    for bad in (None, "0,1", (0.0,), {"lo": 0}, (0.0, "x"), (True, 1.0)):
        with pytest.raises(ParameterError, match="theta3"):
            JointLimits(theta3=bad)  # type: ignore[arg-type]


def test_boundary_rule_widens_every_range_by_the_tolerance():
    lim = JointLimits(theta1=(-1.0, 1.0), theta2=(0.0, 0.5), theta3=(0.2, 2.0))
    tol = 1e-9
    assert lim.widened(tol) == ((-1.0 - tol, 1.0 + tol), (-tol, 0.5 + tol), (0.2 - tol, 2.0 + tol))
    opt = ModelOptions(limits=lim, limit_tol=tol, contact_angle=math.pi, contact_tol=1e-12)
    assert opt.effective_limits == lim.widened(tol)
    assert opt.contact_cos_bound == -1.0 + 1e-12


def test_options_validation():
    with pytest.raises(ParameterError, match="theta1_mode"):
        ModelOptions(theta1_mode="sideways")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="theta1_mode"):
        ModelOptions(theta1_mode=["toward"])  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="contact_angle"):
        ModelOptions(contact_angle=4.0)
    with pytest.raises(ParameterError, match="limits = 'paper' is not a JointLimits"):
        ModelOptions(limits="paper")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="spring_rest"):
        ModelOptions(spring_rest=0.0)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="limit_tol"):
        ModelOptions(limit_tol=-1.0)
