"""Design optimization (issue 11): specs, CMA-ES and NSGA-II runs on the coarse grid, resume, outputs."""

import copy
import json
import math
import re

import numpy as np
import pytest

pytest.importorskip(
    "cma", reason="cma (the optimize extra) is not installed: pip install -e '.[optimize]' (make test installs it)"
)
pytest.importorskip(
    "pymoo", reason="pymoo (the optimize extra) is not installed: pip install -e '.[optimize]' (make test installs it)"
)

from handsynth import HandDesign, ManipulationParams, get_grid, workspace  # noqa: E402
from handsynth.design import JointLimits, ModelOptions, ParameterError  # noqa: E402
from handsynth.hands.handfile import dump_hand, load_hand  # noqa: E402
from handsynth.optimize import OptimizeError, load_history, load_spec, parse_spec, run, shipped_specs  # noqa: E402
from tests.conftest import run_cli  # noqa: E402

COARSE = get_grid("coarse")
OPTIONS = ModelOptions(limits=JointLimits.preset("paper"))

SMALL = {
    "optimize": {"name": "small", "grid": "coarse", "limits": "paper", "budget": 36, "seed": 5},
    "variables": {"pr": [1.0, 2.5], "l": [0.3, 0.7], "tr": [0.6, 1.2]},
    "fixed": {"or": 0.3, "alpha": "pi/3", "beta": "pi/3", "kr": 4},
    "objective": {"maximize": "under_actuated"},
    "start": {"pr": 2.4, "l": 0.32, "tr": 1.15},  # a poor design: far from Pr 1.25, l 0.5
}


def _spec(**changes):
    """SMALL with ``table__key = value`` changes (None deletes)."""
    spec = copy.deepcopy(SMALL)
    for path, value in changes.items():
        table, _, key = path.partition("__")
        if not key:
            if value is None:
                spec.pop(table, None)
            else:
                spec[table] = value
        elif value is None:
            del spec[table][key]
        else:
            spec.setdefault(table, {})[key] = value
    return spec


def _ua(pr, l, tr, Or=0.3, kr=4.0, grid=COARSE):  # noqa: E741
    """The under-actuated count of one design, straight from the engine (an independent route)."""
    d = HandDesign(Pr=pr, l=l, Or=Or, alpha=math.pi / 3, beta=math.pi / 3)
    return workspace(d, ManipulationParams(Kr=kr, Tr=tr), grid, OPTIONS).under_actuated


# -- specs ---------------------------------------------------------------------------------
def test_shipped_specs_parse_and_are_found_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no checkout of optimize/ here
    names = set(shipped_specs())
    assert {"paper-table1-ua-continuous", "paper-all-ua", "robust-objects", "robust-objects-min",
            "torque-front", "ball-can-box"} <= names  # fmt: skip
    for name in names:
        spec = load_spec(name)
        assert spec.baselines, name
    table1 = load_spec("paper-table1-ua-continuous")
    assert table1.variables == {"pr": (1.0, 2.5), "l": (0.3, 0.7), "tr": (0.6, 1.2)}
    assert table1.fixed["kr"] == 4 and table1.fixed["or"] == 0.3 and table1.budget == 600
    front = load_spec("torque-front")
    assert front.method == "nsga2" and [o.sense for o in front.objectives] == ["max", "min"]
    robust = load_spec("robust-objects")
    assert [c["or"] for c in robust.cases] == [0.2, 0.3, 0.4, 0.5]
    assert robust.objectives[0].aggregate == "mean"
    with pytest.raises(OptimizeError, match="neither a file nor a shipped spec; shipped: .*torque-front"):
        load_spec("no-such-study")


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"variables__pr": 1.0}, "variables.pr = 1.0 needs bounds [lower, upper]"),
        ({"variables__pr": [2.0, 1.0]}, "variables.pr = [2, 1]: lower must be below upper"),
        ({"variables__pr": [1.0, 1.0]}, "lower must be below upper"),
        ({"variables__lenght": [0.3, 0.5]}, "unknown parameter variables.lenght"),
        ({"variables__l": [0.3, 1.2]}, "variables.l[1]: l = 1.2 is outside the allowed range"),
        ({"fixed__pr": 1.5}, "pr is both fixed and a variable"),
        ({"fixed__finger1.l": 0.5}, "unknown parameter fixed.finger1.l"),
        ({"variables": {}}, "[variables] is empty"),
        ({"optimize__actuation": "full", "variables__tr": None}, "under_actuated' is not defined for a fully actuated"),
        ({"optimize__actuation": "full"}, "variables.tr: actuation = 'full' has no kr, tr, k2"),
        ({"objective__maximize": "volume"}, "objective.maximize = 'volume'; allowed: kinematic"),
        ({"objective__aggregate": "median"}, "objective.aggregate = 'median'"),
        ({"objective__minimize": "torque_max"}, "needs maximize = METRIC or minimize = METRIC"),
        ({"objective__cases": {"tr": [0.8]}}, "tr is both a variable and a case (objective.cases.tr)"),
        ({"objective__cases": {"or": [0.2]}}, "or is both fixed and a case"),
        ({"constraints": {"palm_diameter": 0.8}}, "constraints: no design within the variables' bounds satisfies"),
        ({"constraints": {"d_over_l": [3.0, 4.0]}}, "satisfies d_over_l together"),
        ({"constraints": {"d_over_l": [2.0, 1.0]}}, "d_over_l = [2, 1] must satisfy 0 <= lowest <= highest"),
        ({"constraints": {"linear": [{"coefficients": {"pr": 1, "l": 1}, "lower": 3.5}]}}, "contradictory"),
        ({"constraints": {"linear": [{"coefficients": {"pr": 1}, "lower": 2, "upper": 1}]}}, "lower = 2 is above"),
        ({"constraints": {"linear": [{"coefficients": {"kr": 1}, "upper": 1}]}}, "coefficients.kr is not a variable"),
        ({"constraints": {"torque_max": -1}}, "constraints.torque_max = -1 must be > 0"),
        ({"constraints": {"torque": 1}}, "unknown key constraints.torque"),
        ({"constraints": {"force_margin_median": 0}}, "constraints.force_margin_median = 0 must be > 0"),
        (
            {
                "optimize__actuation": "full",
                "variables__tr": None,
                "objective__maximize": "fully_actuated",
                "constraints": {"force_margin_median": 1},
            },
            "force_margin_median: the margins are of the under-actuated",
        ),
        ({"objective__maximize": "held"}, "the objective 'held' needs optimize.kp"),
        ({"objective__maximize": "reached"}, "the objective 'reached' needs optimize.kp"),
        ({"objective__maximize": "dexterous", "optimize__kp": 100}, "'dexterous' needs optimize.dexterous = {"),
        ({"optimize__kp": 100, "optimize__dexterous": {"tilt": 20, "spin": 15}}, "no objective is 'dexterous'"),
        (
            {"objective__maximize": "dexterous", "optimize__kp": 100, "optimize__dexterous": {"tilt": 20}},
            "optimize.dexterous = {'tilt': 20} must be { tilt = T, spin = S }",
        ),
        (
            {"objective__maximize": "dexterous", "optimize__kp": 100, "optimize__dexterous": {"tilt": 200, "spin": 5}},
            "optimize.dexterous.tilt = 200 is outside the allowed range [0, 180]",
        ),
        (
            {"objective__maximize": "tilt_max", "optimize__kp": 100, "fixed__tip_radius": 0.05},
            "the reach metrics need point contacts; tip_radius gives the fingers pads",
        ),
        (
            {
                "objective__maximize": "spin_range",
                "optimize__kp": 100,
                "optimize__hand": "yale-model-o-coupled-paper-ranges",
            },
            "the reach metrics (reached, dexterous, tilt_max, spin_range) need six independent inputs",
        ),
        (
            {"optimize__actuation": "full", "variables__tr": None, "objective__maximize": "reached"},
            "'reached' is not defined for a fully actuated",
        ),
        ({"optimize__kp": -5}, "optimize.kp = -5 is outside the allowed range (0, 1e+06]"),
        ({"optimize__method": "nsga2"}, "method = 'nsga2' needs two"),
        ({"optimize__budget": 0}, "optimize.budget = 0 must be a whole number in [1, "),
        ({"optimize__budget": 10**9}, "optimize.budget"),
        ({"optimize__grid": "fine"}, "optimize.grid = 'fine' is not a named grid"),
        ({"optimize__hand": "no-such-hand"}, "optimize.hand: hand: 'no-such-hand' is neither a file nor a preset"),
        ({"start__pr": 3.0}, "start.pr = 3 lies outside the variable's bounds [1, 2.5]"),
        ({"baseline": [{"label": "x", "pr": 1.2}]}, "baseline[0] gives no l"),
        ({"bogus": {}}, "unknown table 'bogus'"),
        (
            {"objective__cases": {"object": ["can-66x101mm"]}},
            "'can-66x101mm' has sizes in SI units; they need the finger length: optimize.finger_length",
        ),
        ({"objective__cases": {"object": ["jar"]}}, "objective.cases.object[0]: --object = 'jar' is neither a preset"),
        ({"objective__cases": {"object": ["box:sides=0.5", "box:sides=0.5"]}}, "objective.cases.object repeats"),
        ({"fixed__object": 3}, "fixed.object = 3 must be an object"),
        (
            {"fixed__object": "box:sides=0.5", "objective__cases": {"object": ["box:sides=0.4"]}},
            "object is both fixed and a case",
        ),
        ({"optimize__finger_length": "10 furlongs", "fixed__object": "ball-65mm"}, "optimize.finger_length"),
    ],
)
def test_bad_specs_are_refused_naming_the_key(changes, needle):
    with pytest.raises(OptimizeError, match=re.escape(needle)):
        parse_spec(_spec(**changes))


def test_bad_spec_on_the_command_line_is_one_line_and_writes_nothing(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(_toml(_spec(variables__pr=[2.0, 1.0])))
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "optimize", str(f), "--out", str(out))
    assert code == 2 and not out.exists()
    assert err.count("\n") == 1 and "variables.pr = [2, 1]: lower must be below upper" in err


# -- runs ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """SMALL on the package's own local cluster (two worker processes)."""
    out = tmp_path_factory.mktemp("opt") / "a"
    return run(parse_spec(SMALL), out, workers=2), out


def test_a_worker_killed_mid_run_changes_nothing(first_run, tmp_path, dask_processes, capsys):
    """The same optimization on ``dask scheduler`` / ``dask worker`` processes, one worker
    SIGKILLed mid-run and another started: the history is the local run's, and the output
    says that a worker was lost."""
    reference, _ = first_run
    killed = []

    def kill_one(done, total):
        if done >= 10 and not killed:
            killed.append(dask_processes.kill_worker())
            dask_processes.add_worker()

    result = run(parse_spec(SMALL), tmp_path / "killed", client=dask_processes.client, progress=kill_one)
    assert killed
    assert list(result.history["key"]) == list(reference.history["key"])
    for col in ("obj_under_actuated", "under_actuated", "fully_actuated", "kinematic"):
        assert np.array_equal(result.history[col], reference.history[col]), col
    assert "handsynth: Dask worker tcp://127.0.0.1:" in capsys.readouterr().err


def test_cma_improves_on_its_start_and_writes_its_outputs(first_run, capsys):
    result, out = first_run
    df = load_history(out)
    assert len(df) == SMALL["optimize"]["budget"] and list(df["eval"]) == list(range(len(df)))
    start = _ua(2.4, 0.32, 1.15)
    best = result.best
    assert best["obj_under_actuated"] > start
    # The search moves toward larger workspaces: its last generation beats its first on average.
    by_gen = df.groupby("generation")["obj_under_actuated"].mean()
    assert by_gen.iloc[-1] > by_gen.iloc[0]
    # Every stored count is the engine's for that design (recomputed here for the best).
    assert best["under_actuated"] == _ua(best["pr"], best["l"], best["tr"])
    assert best["obj_under_actuated"] == df["obj_under_actuated"].max()
    for name in ("best.toml", "summary.json", "convergence.png", "spec.json"):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == len(df) and summary["best"]["key"] == best["key"]
    # best.toml is a hand file that reads back as the best design.
    hf = load_hand(out / "best.toml")
    assert (hf.hand.Pr, hf.hand.l, hf.hand.Or) == pytest.approx((best["pr"], best["l"], 0.3), abs=1e-11)
    # ... with its Kr and Tr: `workspace --hand best.toml` alone gives the optimizer's count (issue 21).
    assert hf.manipulation["Tr"] == pytest.approx(best["tr"], abs=1e-12) and hf.manipulation["Kr"] == 4
    first = (out / "best.toml").read_text().splitlines()[0]
    assert first.startswith("# handsynth workspace --hand best.toml") and "--tr" not in first
    code, text, _ = run_cli(capsys, "workspace", "--hand", str(out / "best.toml"), "--grid", "coarse",
                            "--limits", "paper", "--json")  # fmt: skip
    assert code == 0 and json.loads(text)["under_actuated"] == best["under_actuated"]


def test_same_seed_same_history_and_interrupted_run_resumes_without_reevaluating(first_run, tmp_path, client):
    reference, _ = first_run
    out = tmp_path / "b"
    stop_at = 14

    def interrupt(done, total):
        if done >= stop_at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(parse_spec(SMALL), out, client=client, progress=interrupt)
    partial = load_history(out)  # written on the way out, though the flush is throttled
    assert stop_at <= len(partial) < SMALL["optimize"]["budget"]
    result = run(parse_spec(SMALL), out, client=client)
    df = result.history
    # The same seed asks for the same designs: the resumed run's history is the uninterrupted one's.
    assert list(df["key"]) == list(reference.history["key"])
    assert np.array_equal(df["obj_under_actuated"], reference.history["obj_under_actuated"])
    # The stored rows were replayed, not evaluated again: they keep their first session.
    first = partial["session"].iloc[0]
    assert (df["session"].iloc[: len(partial)] == first).all()
    assert (df["session"].iloc[len(partial) :] != first).all()
    assert result.evaluated == len(df) - len(partial) - int(df["cached"].iloc[len(partial) :].sum())
    engine_rows = df[df["evaluated"] & ~df["cached"]]
    assert engine_rows["key"].is_unique
    # A run of another seed in the same folder is refused; --force starts over.
    with pytest.raises(OptimizeError, match="holds a run of seed 5"):
        run(parse_spec(SMALL), out, client=client, seed=6)


def test_a_smaller_budget_on_a_longer_history_drops_nothing(first_run, tmp_path, client):
    import shutil

    _, out = first_run
    copy_ = tmp_path / "copy"
    shutil.copytree(out, copy_)
    result = run(parse_spec(SMALL), copy_, client=client, budget=20, plots=False)
    assert len(result.history) == 20 and result.evaluated == 0  # all replayed
    assert len(load_history(copy_)) == SMALL["optimize"]["budget"]  # the stored 36 are all kept


def test_infeasible_torque_bound_ends_with_the_least_violating_design(tmp_path, capsys):
    bound = 1e-6  # N m: no design holds a pose with so little torque
    spec = _spec(**{"constraints": {"torque_max": bound}, "optimize__budget": 12})
    f = tmp_path / "tight.toml"
    f.write_text(_toml(spec))
    out = tmp_path / "o"
    code, stdout, _ = run_cli(capsys, "optimize", str(f), "--out", str(out), "--workers", "1", "--no-plots")
    assert code == 1 and "no design satisfied the constraints" in stdout and "least-violating" in stdout
    df = load_history(out)
    assert not df["feasible"].any()
    # The violation is (largest torque - bound) / bound, or 1 where the workspace is empty (no torques).
    torque = df["con_torque_max"].to_numpy(float)
    expected = np.where(np.isfinite(torque), (torque - bound) / bound, 1.0)
    assert np.allclose(df["violation"], expected, rtol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["feasible"] is False
    assert summary["best"]["violation"] == pytest.approx(expected.min(), rel=1e-12)


def test_held_objective_and_margin_constraint_are_the_stability_modules(tmp_path, client):
    """The optimizer's ``held`` objective and ``force_margin_median`` constraint: each row's
    values are those of the reference engine's stability of that design (recomputed here),
    and the violation is (bound - margin) / bound where the margin falls short."""
    from handsynth.model.stability import grasp_stability

    kp, bound = 100.0, 5.0  # k2 / L: about the median margin of the designs near Table 3's best
    spec = parse_spec(_spec(**{"objective": {"maximize": "held"}, "optimize__kp": kp,
                               "constraints": {"force_margin_median": bound}, "optimize__budget": 10,
                               "start": {"pr": 1.3, "l": 0.5, "tr": 0.8}}))  # fmt: skip
    assert spec.needs_stability
    df = run(spec, tmp_path / "held", client=client, plots=False).history
    rows = df[df["evaluated"]].head(4)
    for _, row in rows.iterrows():
        d = HandDesign(Pr=row["pr"], l=row["l"], Or=0.3, alpha=math.pi / 3, beta=math.pi / 3)
        m = ManipulationParams(Kr=4, Tr=row["tr"])
        res = workspace(d, m, COARSE, OPTIONS, engine="numpy")
        idx = res.kinematics.pose_index[res.under]
        n_o = COARSE.n_orientations
        s = grasp_stability(d, m, OPTIONS, COARSE.positions[idx // n_o], COARSE.rotations[idx % n_o], kp)
        assert row["held"] == int((s.kp_star < kp).sum()) == row["obj_held"]
        if len(idx):
            margin = float(np.median(s.force_margin_servo))
            assert row["force_margin_median"] == pytest.approx(margin, rel=1e-9)
            assert row["con_force_margin_median"] == pytest.approx(margin, rel=1e-9)
            assert row["violation"] == pytest.approx(max(0.0, (bound - margin) / bound), rel=1e-9, abs=1e-12)
            assert row["feasible"] == (margin >= bound)
    assert df["feasible"].any() and not df["feasible"].all(), "the bound should split the designs"


def test_a_robust_objective_over_objects_is_the_smallest_of_each_objects_workspace(tmp_path, client, capsys):
    """Issue 40 item 5: the shipped ``ball-can-box`` spec's objective is the smallest under-actuated
    count over a ball, a can and a cube (the presets, on 100 mm fingers); each case's count is
    ``workspace --object`` of that design as a user runs it, and the aggregate their minimum."""
    import json

    from .conftest import run_cli

    spec = load_spec("ball-can-box")
    assert [c["object"] for c in spec.cases] == ["ball-65mm", "can-66x101mm", "cube-50mm"]
    spec = parse_spec({**_toml_data("ball-can-box"), "optimize": {**_toml_data("ball-can-box")["optimize"],
                                                                  "grid": "coarse", "budget": 6}})  # fmt: skip
    df = run(spec, tmp_path / "objects", client=client, plots=False).history
    rows = df[df["evaluated"]].head(3)
    assert len(rows) == 3
    for _, row in rows.iterrows():
        got = []
        for k, name in enumerate(("ball-65mm", "can-66x101mm", "cube-50mm")):
            code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--pr", repr(row["pr"]), "--l",
                                     repr(row["l"]), "--tr", repr(row["tr"]), "--kr", "4", "--object", name,
                                     "--finger-length", "0.1", "--json")  # fmt: skip
            assert code == 0, err
            got.append(json.loads(out)["under_actuated"])
            assert row[f"under_actuated_case{k + 1}"] == got[-1], name
        assert row["obj_min_under_actuated"] == min(got)
    assert len({tuple(r[f"under_actuated_case{k}"] for k in (1, 2, 3)) for _, r in rows.iterrows()}) > 1


def _toml_data(name: str) -> dict:
    import tomllib

    from handsynth.optimize import find_spec

    return tomllib.loads(find_spec(name).read_text())


def test_reach_objectives_are_the_lattice_reach_of_each_design(tmp_path, client, capsys):
    """The optimizer's reach metrics (issue 30 item 4): each row's ``reached``, ``tilt_max``,
    ``spin_range`` and ``dexterous`` are those of ``reachable(method="lattice")`` of that design
    on the reference engine (recomputed here, the ranges and the dexterous positions counted
    from the reached poses by hand), a design that holds nothing reaches 0, and best.toml's
    ``reach`` line gives the optimizer's count."""
    from handsynth.manipulate import reachable

    kp, dex = 100.0, {"tilt": 25, "spin": 0}  # the coarse grid: tilt 0, 22.5, 45 deg; spin 0, +-30 deg
    spec = parse_spec(_spec(**{"objective": {"maximize": "dexterous"}, "optimize__kp": kp,
                               "optimize__dexterous": dex, "optimize__budget": 6,
                               "start": {"pr": 1.3, "l": 0.5, "tr": 0.8}}))  # fmt: skip
    assert spec.needs_reach and not spec.needs_stability
    result = run(spec, tmp_path / "reach", client=client, plots=False)
    df = result.history
    rows = df[df["evaluated"]]
    assert (rows["reached"] > 0).any()
    for _, row in rows.head(3).iterrows():
        d = HandDesign(Pr=row["pr"], l=row["l"], Or=0.3, alpha=math.pi / 3, beta=math.pi / 3)
        m = ManipulationParams(Kr=4, Tr=row["tr"])
        try:
            r = reachable(d, params=m, options=OPTIONS, kp=kp, grid=COARSE, method="lattice", check=0,
                          engine="numpy")  # fmt: skip
        except ParameterError:  # nothing held to start from
            assert row["reached"] == 0 and row["tilt_max"] == 0 and row["dexterous"] == 0
            continue
        assert row["reached"] == r.n
        tilt = np.degrees(np.arccos(np.clip(r.R[:, 2, 2], -1, 1)))
        assert row["tilt_max"] == pytest.approx(tilt.max(), abs=1e-9)
        # The dexterous positions, counted from the reached cells: every wanted orientation there.
        g = r.grid
        n_o = g.n_orientations
        t = np.degrees(np.arccos(np.clip(g.rotations[:, 2, 2], -1, 1)))
        s_ = np.degrees(np.arctan2(g.rotations[:, 1, 0] - g.rotations[:, 0, 1], g.rotations[:, 0, 0]
                                   + g.rotations[:, 1, 1]))  # fmt: skip
        want = set(np.flatnonzero((t <= dex["tilt"] + 1e-9) & (np.abs(s_) <= dex["spin"] + 1e-9)).tolist())
        got: dict[int, set] = {}
        for c in r.grid_cells.tolist():
            got.setdefault(c // n_o, set()).add(c % n_o)
        assert row["dexterous"] == row["obj_dexterous"] == sum(want <= o for o in got.values())
    best = result.best
    assert best["obj_dexterous"] == df["obj_dexterous"].max()
    line = next(x for x in (tmp_path / "reach" / "best.toml").read_text().splitlines() if "handsynth reach" in x)
    cmd = line.removeprefix("# handsynth ").replace("best.toml", str(tmp_path / "reach" / "best.toml")).split()
    code, text, _ = run_cli(capsys, *cmd, "--limits", "paper", "--json")
    out = json.loads(text)
    assert code == 0 and out["reached"] == best["reached"]
    assert out["dexterous"]["positions"] == best["dexterous"]


def _toml(d: dict) -> str:
    """A small TOML writer for the test specs (tables of scalars, lists and inline tables)."""

    def value(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, dict):
            return "{ " + ", ".join(f'"{k}" = {value(x)}' for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = []
    for table, body in d.items():
        if isinstance(body, list):
            for item in body:
                lines.append(f"[[{table}]]")
                lines += [f'"{k}" = {value(v)}' for k, v in item.items()]
        else:
            lines.append(f"[{table}]")
            lines += [f'"{k}" = {value(v)}' for k, v in body.items()]
    return "\n".join(lines) + "\n"


def test_linear_constraints_skip_the_engine_and_rank_by_violation(tmp_path, client):
    # pr - 2 l <= 0.4 (a palm at most 0.4 larger than two proximal links), written by hand.
    spec = parse_spec(
        _spec(
            **{
                "constraints": {"linear": [{"coefficients": {"pr": 1, "l": -2}, "upper": 0.4}]},
                "optimize__budget": 24,
                "start": None,
            }
        )  # fmt: skip
    )
    df = run(spec, tmp_path / "lin", client=client, plots=False).history
    gap = (df["pr"] - 2 * df["l"] - 0.4) / math.sqrt(5)
    outside = gap > 0
    assert outside.any() and (~outside).any()
    assert not df.loc[outside, "evaluated"].any() and df.loc[~outside, "evaluated"].all()
    assert np.allclose(df.loc[outside, "violation"], gap[outside], rtol=1e-9)
    assert df.loc[outside, "under_actuated"].isna().all()
    assert (df.loc[outside, "error"].str.contains("outside the linear constraints: linear\\[0\\]")).all()


def test_nsga2_front_is_the_non_dominated_set_of_the_history(tmp_path, client):
    spec = parse_spec(
        {
            "optimize": {"name": "front", "grid": "coarse", "limits": "paper", "budget": 48, "popsize": 12, "seed": 2},
            "variables": {"kr": [0.5, 30], "tr": [0.6, 1.2]},
            "fixed": {"pr": 1.25, "l": 0.5, "or": 0.3, "alpha": "pi/3", "beta": "pi/3"},
            "objectives": [{"maximize": "under_actuated"}, {"minimize": "torque_max"}],
            "baseline": [{"label": "Kr 4, Tr 0.8", "kr": 4, "tr": 0.8}],
        }
    )
    out = tmp_path / "front"
    result = run(spec, out, client=client)
    assert result.front is not None and len(result.front) >= 2 and (out / "pareto.png").exists()
    df = result.history
    ok = df[df["feasible"]]
    ua, tq = ok["obj_under_actuated"].to_numpy(), ok["obj_torque_max"].to_numpy()
    # Brute force: a feasible design is on the front iff no other one is at least as good in
    # both objectives and better in one.
    dominated = np.array([np.any((ua >= a) & (tq <= t) & ((ua > a) | (tq < t))) for a, t in zip(ua, tq, strict=True)])
    expected = set(ok.loc[~dominated & ~ok["cached"], "key"])
    assert set(result.front["key"]) == expected
    # The torque objective is the engine's largest motor torque over the workspace.
    b = result.baselines[0]
    res = workspace(HandDesign(Pr=1.25, l=0.5, Or=0.3, alpha=math.pi / 3, beta=math.pi / 3),
                    ManipulationParams(Kr=4, Tr=0.8), COARSE, OPTIONS)  # fmt: skip
    assert b["obj_torque_max"] == pytest.approx(res.motor_torque().max(), rel=1e-12)
    assert b["obj_under_actuated"] == res.under_actuated


def test_robust_objective_is_the_mean_and_min_over_the_object_sizes(tmp_path, client):
    spec = _spec(**{"fixed__or": None, "objective__cases": {"or": [0.2, 0.4]}, "optimize__budget": 8})
    df = run(parse_spec(spec), tmp_path / "mean", client=client, plots=False).history
    differ = df[df["under_actuated_case1"] != df["under_actuated_case2"]]
    assert len(differ), "every design held the two objects equally: the test would not tell mean from max"
    row = differ.iloc[-1]
    each = [_ua(row["pr"], row["l"], row["tr"], Or=o) for o in (0.2, 0.4)]
    assert [row["under_actuated_case1"], row["under_actuated_case2"]] == each
    assert row["obj_mean_under_actuated"] == pytest.approx(np.mean(each))
    spec["objective"]["aggregate"] = "min"
    df = run(parse_spec(spec), tmp_path / "min", client=client, plots=False).history
    row = df[df["under_actuated_case1"] != df["under_actuated_case2"]].iloc[-1]
    assert row["obj_min_under_actuated"] == min(_ua(row["pr"], row["l"], row["tr"], Or=o) for o in (0.2, 0.4))


def test_general_hand_variables_move_its_fingers(tmp_path, client):
    spec = parse_spec(
        {
            "optimize": {"name": "ihy", "grid": "coarse", "budget": 6, "seed": 1, "hand": "ihy-general"},
            "variables": {"finger1": {"l": [0.45, 0.7]}, "finger2.gamma": [0.5, 0.9]},
            "fixed": {"kr": 4, "tr": 0.9},
            "objective": {"maximize": "under_actuated"},
            "constraints": {"d_over_l": [0.4, 1.5], "palm_diameter": 1.0},
        }
    )
    assert spec.names == ("finger1.l", "finger2.gamma")
    hand, _ = spec.build(spec.values({"finger1.l": 0.6, "finger2.gamma": 0.7}, {}))
    base = load_hand("ihy-general").hand
    assert hand.fingers[0].l == 0.6 and hand.fingers[1].gamma == 0.7
    assert hand.fingers[2] == base.fingers[2] and hand.fingers[0].d == base.fingers[0].d
    out = tmp_path / "ihy"
    result = run(spec, out, client=client, plots=False)
    best = result.best
    h = load_hand(out / "best.toml").hand  # a general hand file
    assert h.fingers[0].l == pytest.approx(best["finger1.l"]) and h.fingers[1].gamma == pytest.approx(
        best["finger2.gamma"]
    )
    res = workspace(h, ManipulationParams(Kr=4, Tr=0.9), COARSE)
    assert res.under_actuated == best["under_actuated"]
    # d/l within [0.4, 1.5]: rows on finger 1's l (d fixed); the palm (radii fixed, 2 x 0.416 <= 1)
    # needs no row; a palm diameter of 0.8 excludes the hand outright.
    assert [name for name, _, _ in spec.linear] == ["d_over_l", "d_over_l"]
    raw = {"optimize": {"grid": "coarse", "hand": "ihy-general"}, "variables": {"finger1.l": [0.45, 0.7]},
           "objective": {"maximize": "under_actuated"}, "constraints": {"palm_diameter": 0.8}}  # fmt: skip
    with pytest.raises(OptimizeError, match="constraints.palm_diameter excludes every design"):
        parse_spec(raw)


def test_hand_files_round_trip_through_dump_hand(tmp_path):
    for name in ("paper-table3-best", "ihy-general", "yale-model-o"):
        hf = load_hand(name)
        f = tmp_path / f"{name}.toml"
        f.write_text(dump_hand(hf.hand, name, "round trip", comments=("a comment",)))
        again = load_hand(f).hand
        if isinstance(hf.hand, HandDesign):
            assert again == hf.hand
        else:
            assert again.close_to(hf.hand, tol=0.0), name


def test_without_the_optimize_extra_the_error_says_what_to_install(monkeypatch, tmp_path):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "cma" else real(name, *a))
    with pytest.raises(ParameterError, match=re.escape("optimization needs cma: pip install 'handsynth[optimize]'")):
        run(parse_spec(SMALL), tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_a_design_asked_for_twice_in_one_generation_is_evaluated_once(tmp_path, client):
    from handsynth.optimize.runner import _Evaluator

    spec = parse_spec(_spec(**{"start": None}))
    ev = _Evaluator(spec, client, None, [], tmp_path / "h.parquet", None)
    x = np.array([0.2, 0.5, 0.5])
    rows = ev([x, np.array([0.7, 0.4, 0.5]), x.copy()])
    assert ev.evaluated == 2
    assert [r["cached"] for r in rows] == [False, False, True]
    assert rows[2]["key"] == rows[0]["key"] and rows[2]["under_actuated"] == rows[0]["under_actuated"]
    # A later generation asking again: from the memo, not the engine.
    again = ev([x])
    assert ev.evaluated == 2 and again[0]["cached"] and again[0]["eval"] == 3


def test_a_run_that_finds_nothing_better_than_its_baseline_says_so(tmp_path, capsys):
    """Six evaluations from a poor start cannot reach the paper's design: the summary says
    plainly that no design better than the baseline was found; a robust spec's case columns
    are printed with their values, not as ``_case2`` (issue 21)."""
    spec = _spec(**{"optimize__budget": 6, "baseline": [{"label": "Table 3 best", "pr": 1.25, "l": 0.5, "tr": 0.8}]})
    f = tmp_path / "short.toml"
    f.write_text(_toml(spec))
    code, out, _ = run_cli(capsys, "optimize", str(f), "--out", str(tmp_path / "o"), "--workers", "1", "--no-plots")
    assert code == 0
    best = json.loads((tmp_path / "o" / "summary.json").read_text())["best"]["obj_under_actuated"]
    assert best < _ua(1.25, 0.5, 0.8)  # the premise: the baseline is better
    assert "No design better than the baseline Table 3 best was found" in out and "optimize.budget, now 6" in out
    robust = _spec(**{"fixed__or": None, "objective__cases": {"or": [0.2, 0.4]}, "optimize__budget": 4})
    f.write_text(_toml(robust))
    code, out, _ = run_cli(capsys, "optimize", str(f), "--out", str(tmp_path / "r"), "--workers", "1", "--no-plots")
    assert code == 0 and "under_actuated [or = 0.4] = " in out and "_case2" not in out


def test_convergence_labels_are_words_and_the_papers_count_is_named():
    """The convergence plot's axis says what is optimized in words, and a baseline that is a
    published design on the paper grid gets the paper's own count beside our engine's
    (issue 21): Table 3's eq. 15 design is table3[7], 52,441 poses."""
    from handsynth.optimize.report import _label, _published

    spec = load_spec("paper-table1-ua-continuous")
    assert _label(spec.objectives[0]) == "under-actuated workspace (poses)"
    paper = next(b for label, b in spec.baselines if "Table 3" in label)
    got = _published(spec, paper)
    assert got == {"case": "table3[7]", "fully_actuated": 117999, "under_actuated": 52441}
    assert _published(parse_spec(SMALL), {"pr": 1.25, "l": 0.5, "tr": 0.8}) is None  # the coarse grid
    robust = load_spec("robust-objects")
    assert _label(robust.objectives[0]).startswith("mean over the cases of the under-actuated workspace")


def test_a_spec_hand_files_manipulation_is_its_default():
    """``optimize.hand`` naming a file with ``[manipulation]``: its Kr and Tr are the fixed
    values the spec does not give, as on the command line; the spec's own still win."""
    spec = parse_spec({"optimize": {"name": "h", "grid": "coarse", "hand": "paper-table3-best", "budget": 4},
                       "variables": {"l": [0.4, 0.6]}, "objective": {"maximize": "under_actuated"}})  # fmt: skip
    assert (spec.fixed["kr"], spec.fixed["tr"], spec.fixed["pr"]) == (4.0, 0.8, 1.25)
    spec = parse_spec({"optimize": {"name": "h", "grid": "coarse", "hand": "paper-table3-best", "budget": 4},
                       "variables": {"l": [0.4, 0.6]}, "fixed": {"tr": 1.0},
                       "objective": {"maximize": "under_actuated"}})  # fmt: skip
    assert (spec.fixed["kr"], spec.fixed["tr"]) == (4.0, 1.0)
