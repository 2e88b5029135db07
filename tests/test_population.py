"""The population entry point (issue 13): many geometries in one call, the same results as one by one."""

import math

import numpy as np
import pytest

from handsynth import HandDesign, ManipulationParams, get_grid
from handsynth.design import ParameterError
from handsynth.engines import evaluate, evaluate_population
from handsynth.handfile import load_hand

GRID = get_grid("coarse")


def test_population_gives_each_designs_own_results():
    designs = [HandDesign(Pr=pr, l=l, Or=0.3, alpha=math.pi / 3, beta=b)
               for pr, l, b in ((1.25, 0.5, math.pi / 3), (1.5, 0.4, 1.0), (1.0, 0.6, 1.2))]  # fmt: skip
    designs.append(load_hand("ihy-general").hand)
    params = [[ManipulationParams(Kr=4, Tr=0.8)], [ManipulationParams(Kr=7, Tr=t) for t in (0.8, 0.9, 1.0)],
              [ManipulationParams(Kr=2, Tr=1.1, mu=0.5)], [ManipulationParams(Kr=4, Tr=0.9)]]  # fmt: skip
    pop = evaluate_population(designs, params, GRID, threads=2)
    assert [len(r) for r in pop] == [len(p) for p in params]
    for d, p, got in zip(designs, params, pop, strict=True):
        ref = evaluate(d, p, GRID, detail=False)
        for a, b in zip(ref, got, strict=True):
            assert a.counts() == b.counts() and b.params == a.params
            assert np.array_equal(a.mask("under_actuated"), b.mask("under_actuated"))
            assert np.array_equal(a.motor_torque(), b.motor_torque())
    # Distinct designs give distinct answers: the results are not one design's repeated.
    assert len({r[0].counts()["kinematic"] for r in pop}) == len(designs)


def test_population_bad_input():
    with pytest.raises(ParameterError, match="same length"):
        evaluate_population([HandDesign()], [], GRID)
    with pytest.raises(ParameterError, match="threads = 0"):
        evaluate_population([HandDesign()], [[ManipulationParams()]], GRID, threads=0)
    with pytest.raises(ParameterError, match="params_list is empty"):
        evaluate_population([HandDesign()], [[]], GRID)
    assert evaluate_population([], [], GRID) == []
