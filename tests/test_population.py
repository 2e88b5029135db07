"""The population entry point (issue 13): many geometries in one call, the same results as one by one."""

import math

import numpy as np
import pytest

from handsynth import HandDesign, ManipulationParams, get_grid
from handsynth.design import ParameterError
from handsynth.engines import evaluate, evaluate_population
from handsynth.hands.handfile import load_hand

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


# -- the population inside the sweep runner and the optimizer ------------------------------


def test_batches_are_single_units_on_one_thread_and_populations_on_several():
    from handsynth.sweep.runner import MAX_BATCH, batches

    items = list(range(50))
    assert batches(items, 2, None) == [[i] for i in items]
    assert batches(items, 2, 1) == [[i] for i in items]
    two = batches(items, 2, 2)  # 50 / (4 batches a worker x 2 workers) -> 7 a batch
    assert [len(b) for b in two] == [7] * 7 + [1] and sum(two, []) == items
    assert all(len(b) == 2 for b in batches(list(range(6)), 8, 2)[:-1])  # never fewer than the threads
    assert max(len(b) for b in batches(list(range(1000)), 1, 2)) == MAX_BATCH * 2


def test_sweep_units_as_a_population_give_the_rows_of_one_by_one():
    import dataclasses

    from handsynth.sweep import load_spec
    from handsynth.sweep.runner import evaluate_unit, evaluate_units

    spec = load_spec("paper-table1-ua")
    spec_dict = spec.to_dict()
    units = [dataclasses.replace(u, grid="coarse") for u in spec.units()[::40][:4]]
    together = evaluate_units(units, spec_dict, threads=2)
    for unit, rows in zip(units, together, strict=True):
        alone = evaluate_unit(unit, spec_dict, threads=2)
        assert len(rows) == len(unit.manipulation) == len(alone)
        for a, b in zip(alone, rows, strict=True):
            a.pop("seconds"), b.pop("seconds")
            np.testing.assert_equal(b, a)  # NaN where the workspace is empty, on both sides
        g, m = unit.geometry, unit.manipulation[-1]
        ref = evaluate(
            HandDesign(Pr=g["pr"], l=g["l"], Or=g["or"], alpha=g["alpha"], beta=g["beta"]),
            [ManipulationParams(Kr=m["kr"], Tr=m["tr"], k2=m["k2"], mu=m["mu"])],
            GRID, spec.model_options(), engine="numpy", detail=False,
        )[0]  # fmt: skip
        assert rows[-1]["under_actuated"] == ref.under_actuated and rows[-1]["kinematic"] == ref.kinematic
    assert len({rows[0]["kinematic"] for rows in together}) > 1


def test_optimizer_batch_keeps_each_designs_outcome_and_error():
    from handsynth.optimize import parse_spec
    from handsynth.optimize.evaluate import evaluate_point, evaluate_points
    from tests.test_optimize import _spec, _ua

    spec = parse_spec(_spec())
    points = [{"pr": 1.25, "l": 0.5, "tr": 0.9}, {"pr": 1.25, "l": 1.5, "tr": 0.9}, {"pr": 1.5, "l": 0.4, "tr": 0.8}]
    batch = evaluate_points(spec, points, threads=2)
    assert batch[1]["cases"] is None and "l = 1.5" in batch[1]["error"]
    for k in (0, 2):
        assert batch[k]["error"] == ""
        assert batch[k]["cases"] == evaluate_point(spec, points[k], threads=1)["cases"]
        assert batch[k]["cases"][0]["under_actuated"] == _ua(points[k]["pr"], points[k]["l"], points[k]["tr"])
