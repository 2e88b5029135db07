import math

import pytest

from handsynth.expr import parse_number


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1.0472", 1.0472),
        ("pi/3", math.pi / 3),
        ("-pi/6", -math.pi / 6),
        ("2*pi/30", math.pi / 15),
        (" 0.5 ", 0.5),
        ("0.15*cos(pi/3)", 0.075),
        ("sqrt(3)/2", 0.8660254037844386),
        ("-0.13*sin(2*pi/3)", -0.11258330249197703),
        ("radians(30)", math.pi / 6),
        ("tan(pi/4)", 1.0),
    ],
)
def test_parse(text, value):
    assert parse_number(text) == pytest.approx(value)


def test_non_finite_parse_for_the_model_to_reject():
    assert math.isnan(parse_number("nan")) and parse_number("-inf") == -math.inf


@pytest.mark.parametrize(
    "text",
    [
        "abc",
        "pi/0",
        "__import__('os')",
        "1e",
        "",
        "2**3",
        "True",
        "exp(1)",
        "cos(1, 2)",
        "cos",
        "cos(x=1)",
        "sqrt(-1)",
        "sin(pi)(1)",
        "picos(1)",
    ],
)
def test_reject(text):
    with pytest.raises(ValueError, match="is not a number"):
        parse_number(text)
