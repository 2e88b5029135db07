"""Sweep specs, the Dask runner and the resumable results store (on small specs, coarse grids)."""

import datetime as dt

import numpy as np
import pandas as pd
import pytest

from handsynth import HandDesign, ManipulationParams, evaluate, get_grid
from handsynth.cli import main
from handsynth.sweep import SpecError, load, load_spec, parse_spec, run, shipped_specs

SHIPPED = shipped_specs()  # the package's own copies: no checkout of sweeps/ needed

SMALL = {
    "sweep": {"name": "small", "grid": "coarse"},
    "fixed": {"alpha": "pi/3", "beta": "pi/3"},
    "axes": {
        "pr": [1.25, 1.5],
        "l": [0.4, 0.5, 0.6],
        "or": [0.3],
        "kr": [4, 7],
        "tr": {"start": 0.8, "stop": 1.0, "step": 0.1},
    },
}


def test_paper_specs_resolve_to_the_papers_counts():
    counts = {name: (len(s.units()), s.n_workspaces) for name, f in SHIPPED.items() for s in [load_spec(f)]}
    assert counts["paper-table1-fa"] == (175, 175)
    assert counts["paper-table1-ua"] == (175, 6125)
    assert counts["paper-symmetry"] == (175, 2100)
    assert counts["paper-discretization"] == (140, 140)
    assert set(counts) == {
        f"paper-{n}" for n in ("table1-fa", "table1-ua", "symmetry", "stiffness", "palm", "discretization")
    }


def _with(**changes):
    spec = {k: dict(v) for k, v in SMALL.items()}
    for path, value in changes.items():
        table, key = path.split("__")
        if value is None:
            del spec[table][key]
        else:
            spec[table][key] = value
    return spec


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"axes__lenght": [0.4]}, "unknown key axes.lenght"),
        ({"sweep__grd": "paper"}, "unknown key sweep.grd"),
        ({"axes__l": []}, "axes.l is empty"),
        ({"axes__tr": {"start": 1.0, "stop": 0.8, "step": 0.1}}, "axes.tr: stop = 0.8 is below start = 1"),
        ({"axes__tr": {"start": 0.8, "stop": 1.0, "step": 0}}, "axes.tr.step = 0 must be > 0"),
        ({"axes__tr": {"start": 0.8, "stop": 1.0}}, "axes.tr: missing 'step'"),
        ({"axes__l": [0.4, 1.2]}, "axes.l: l = 1.2 is outside the allowed range [0.01, 0.99]"),
        ({"axes__or": [0.3, 4.0]}, "axes.or: Or = 4 is outside the allowed range"),
        ({"fixed__mu": -1}, "fixed.mu: mu = -1 is outside"),
        ({"fixed__alpha": "pi/x"}, "fixed.alpha = 'pi/x' is not a number"),
        ({"fixed__l": 0.5}, "l is both fixed and an axis"),
        ({"sweep__grid": "huge"}, "sweep.grid = 'huge' is not a named grid"),
        ({"axes__grid": ["paper", "nope"]}, "axes.grid: 'nope' is not a named grid"),
        # values of the wrong TOML type
        ({"fixed__mu": [0.7]}, "fixed.mu = [0.7] is not a number"),
        ({"fixed__mu": {"a": 1}}, "fixed.mu = {'a': 1} is not a number"),
        ({"fixed__mu": dt.date(2024, 1, 1)}, "fixed.mu = datetime.date(2024, 1, 1) is not a number"),
        ({"fixed__mu": True}, "fixed.mu = True is not a number"),
        ({"axes__l": [[0.4, 0.5]]}, "axes.l[0] = [0.4, 0.5] is not a number"),
        ({"axes__tr": {"start": [0.8], "stop": 1.0, "step": 0.1}}, "axes.tr.start = [0.8] is not a number"),
        ({"sweep__grid": ["paper"]}, "sweep.grid = ['paper'] must be a string"),
        ({"sweep__limits": {"a": 1}}, "sweep.limits = {'a': 1} must be a string"),
        ({"sweep__outputs": [["counts"]]}, "sweep.outputs = [['counts']]"),
        ({"sweep__outputs": ["counts", "counts"]}, "distinct names"),
        ({"sweep__kp": 100}, "sweep.kp is for the 'stability' output"),
        (
            {"sweep__outputs": ["counts", "stability"], "sweep__kp": -3},
            "sweep.kp = -3 is outside the allowed range (0, 1e+06]",
        ),
        # overflowing steps and bounds, over-long literals
        ({"axes__tr": {"start": -1e308, "stop": 1e308, "step": 1e-300}}, "axes.tr has more than 100,000 values"),
        ({"axes__tr": {"start": 0.5, "stop": 1e308, "step": 1e-3}}, "axes.tr has more than 100,000 values"),
        ({"fixed__mu": "1" * 5000}, "fixed.mu = '1111"),
        ({"fixed__mu": 10**400}, "too large for a number"),
        # products that do not fit in time or memory
        (
            {"axes__kr": {"start": 0, "stop": 99, "step": 0.01}, "axes__mu": {"start": 0, "stop": 9.9, "step": 0.1}},
            "manipulation sets (kr x tr x k2 x mu) per geometry; at most 10,000",
        ),
        (
            {
                "axes__pr": {"start": 0.1, "stop": 100, "step": 0.001},
                "axes__l": {"start": 0.1, "stop": 0.9, "step": 0.001},
            },
            "units (geometries x grids); at most 1,000,000",
        ),
        (
            {
                "sweep__grid": "fig5-6",
                "sweep__engine": "numpy",
                "axes__pr": {"start": 0.1, "stop": 100, "step": 0.1},
                "axes__l": {"start": 0.1, "stop": 0.9, "step": 0.01},
            },
            "CPU-days",
        ),
    ],
)
def test_malformed_spec_refused_naming_the_key(changes, needle, tmp_path):
    with pytest.raises(SpecError) as err:
        parse_spec(_with(**changes))
    assert needle in str(err.value)


def test_malformed_spec_refused_before_any_work(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[axes]\nl = []\n")
    out = tmp_path / "out"
    assert main(["sweep", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "handsynth sweep: error: spec: axes.l is empty"
    assert not out.exists()


def _expected(df):
    """Recompute a few rows directly, one unit at a time."""
    for (pr, l_), rows in list(df.groupby(["pr", "l"]))[:2]:
        design = HandDesign(Pr=pr, l=l_, Or=0.3)
        params = [ManipulationParams(Kr=r.kr, Tr=r.tr) for r in rows.itertuples()]
        direct = evaluate(design, params, get_grid(rows.grid.iloc[0]), detail=False)
        assert rows.under_actuated.tolist() == [d.under_actuated for d in direct]
        assert rows.fully_actuated.tolist() == [d.fully_actuated for d in direct]


def _check_table(df, spec):
    assert len(df) == spec.n_workspaces
    assert not df.duplicated(subset=["pr", "l", "or", "kr", "tr", "grid"]).any()
    assert set(df.unit) == {u.key for u in spec.units()}


def test_run_interrupt_resume(client, tmp_path):
    spec = parse_spec(SMALL)
    out = tmp_path / "run"
    calls = []

    def stop_after_two(done, total):
        calls.append(done)
        if done >= 2 and len(calls) > 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(spec, out, client=client, progress=stop_after_two)
    assert len(list((out / "parts").glob("*.parquet"))) == 2  # the finished units, no more
    assert not list((out / "parts").glob(".*"))  # no half-written part

    seen = []
    df = run(spec, out, client=client, progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (2, 6)  # resumed: two units skipped
    assert seen[-1] == (6, 6)
    _check_table(df, spec)
    _expected(df)
    assert load(out).equals(df)
    for col in ("pr", "l", "or", "alpha", "beta", "kr", "tr", "k2", "mu", "grid", "kinematic", "fully_actuated",
                "under_actuated", "ua_centroid_x", "ua_centroid_z", "torque_median", "torque_max", "seconds",
                "engine", "version"):  # fmt: skip
        assert col in df.columns
    again = []
    run(spec, out, client=client, progress=lambda d, t: again.append(d))
    assert again == [6]  # nothing left to do


def test_stability_output_is_the_stability_modules(client, tmp_path):
    """A sweep with the ``stability`` output: each row's stable and held counts, kp* quantiles
    and median margins are those of the reference engine's stability of that workspace."""
    from handsynth import ModelOptions
    from handsynth.model.stability import grasp_stability

    kp = 80.0
    spec = parse_spec(_with(**{"sweep__outputs": ["counts", "stability"], "sweep__kp": kp,
                               "axes__l": [0.5], "axes__or": [0.5], "axes__kr": [1, 4],
                               "axes__tr": [1.3]}))  # fmt: skip
    df = run(spec, tmp_path / "st", client=client)
    assert len(df) == 4 and {"stable", "held", "kp_for_50", "force_margin_median"} <= set(df.columns)
    grid = get_grid("coarse")
    n_o = grid.n_orientations
    for _, r in df.iterrows():
        design = HandDesign(Pr=r.pr, l=r.l, Or=r["or"], alpha=r.alpha, beta=r.beta)
        params = ManipulationParams(Kr=r.kr, Tr=r.tr)
        res = evaluate(design, [params], grid, engine="numpy")[0]
        idx = res.kinematics.pose_index[res.under]
        s = grasp_stability(design, params, ModelOptions(), grid.positions[idx // n_o], grid.rotations[idx % n_o], kp)
        assert r.stable == int(s.stable.sum()) and r.held == int((s.kp_star < kp).sum())
        assert r.kp_for_50 == pytest.approx(np.quantile(s.kp_star, 0.5, method="higher"), rel=1e-9)
        assert r.force_margin_median == pytest.approx(np.median(s.force_margin_servo), rel=1e-9)
    assert df.stable.sum() > 0  # Kr 1, Tr 1.3 on the wide palm has force-control-stable poses


def test_an_object_axis_sweeps_the_designs_over_objects(client, tmp_path, capsys):
    """Issue 40 item 5: ``axes.object`` (``--object``'s texts, mm through ``sweep.finger_length``):
    one unit per geometry and object, an ``object`` column (a ball's sweep has none, as before),
    and each row's counts are ``workspace --object`` of that design as a user runs it."""
    import json

    from .conftest import run_cli

    objects = ["box:sides=0.5/0.5/0.5,rounding=0.05", "can-66x101mm"]
    spec = parse_spec(_with(**{"axes__object": objects, "sweep__finger_length": "100mm", "axes__l": [0.5],
                               "axes__kr": [4], "axes__tr": [0.8]}))  # fmt: skip
    assert len(spec.units()) == 4 and spec.n_units == 4
    df = run(spec, tmp_path / "obj", client=client)
    assert len(df) == 4 and sorted(set(df["object"])) == sorted(objects)
    for _, r in df.iterrows():
        code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--pr", repr(r.pr), "--l", repr(r.l),
                                 "--alpha", "pi/3", "--beta", "pi/3", "--kr", "4", "--tr", "0.8", "--object",
                                 r["object"], "--finger-length", "0.1", "--json")  # fmt: skip
        assert code == 0, err
        got = json.loads(out)
        assert (r.kinematic, r.under_actuated) == (got["kinematic"], got["under_actuated"]), r["object"]
    from handsynth.sweep.store import result_schema

    assert "object" in result_schema(spec).names and "object" not in result_schema(parse_spec(SMALL)).names
    with pytest.raises(SpecError, match="has sizes in SI units; they need sweep.finger_length"):
        parse_spec(_with(**{"axes__object": ["can-66x101mm"]}))
    with pytest.raises(SpecError, match=r"axes.object\[0\]: --object = 'jar' is neither a preset"):
        parse_spec(_with(**{"axes__object": ["jar"]}))


def test_changed_spec_refused_unless_forced(client, tmp_path):
    out = tmp_path / "run"
    run(parse_spec(SMALL), out, client=client)
    changed = parse_spec(_with(axes__l=[0.5, 0.6, 0.7]))
    with pytest.raises(SpecError, match="different spec .first difference: axes.l"):
        run(changed, out, client=client)
    seen = []
    df = run(changed, out, client=client, force=True, progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (4, 6)  # l = 0.5 and 0.6 reused
    _check_table(df, changed)


_SLOW_UNITS = {  # units of ~0.3 s (reference engine, 190k poses) so that a worker dies mid-sweep
    "sweep": {"name": "faults", "grid": "fig5-1", "engine": "numpy"},
    "fixed": {"or": 0.3},
    "axes": {"pr": [1.0, 1.25, 1.5, 1.75], "l": [0.4, 0.5, 0.6], "kr": [4], "tr": [0.8, 0.9]},
}
_RESULT_COLUMNS = ["unit", "pr", "l", "or", "kr", "tr", "kinematic", "fully_actuated", "under_actuated",
                   "ua_centroid_x", "ua_centroid_z", "torque_median", "torque_max"]  # fmt: skip


def test_dead_worker_loses_and_duplicates_nothing(dask_processes, tmp_path, capsys):
    """A ``dask worker`` process SIGKILLed mid-sweep and another started: the rows are a local
    cluster's, none twice, none missing, and the output says that a worker was lost."""
    spec = parse_spec(_SLOW_UNITS)
    killed = []

    def kill_one(done, total):
        if done >= 1 and not killed:
            killed.append(dask_processes.kill_worker())
            dask_processes.add_worker()

    df = run(spec, tmp_path / "run", client=dask_processes.client, progress=kill_one)
    assert killed and killed[0] not in dask_processes.worker_pids()
    _check_table(df, spec)
    _expected(df)
    assert "handsynth: Dask worker tcp://127.0.0.1:" in capsys.readouterr().err
    local = run(spec, tmp_path / "local", workers=2)  # the package's own local cluster
    key = ["pr", "l", "kr", "tr"]
    pd.testing.assert_frame_equal(df.sort_values(key)[_RESULT_COLUMNS].reset_index(drop=True),
                                  local.sort_values(key)[_RESULT_COLUMNS].reset_index(drop=True))  # fmt: skip


def test_cli_sweep_local_cluster(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(
        '[sweep]\nname = "cli"\ngrid = "tiny"\n[axes]\npr = [1.25, 1.5]\nl = [0.5]\nkr = [4]\ntr = [0.8, 0.9]\n'
    )
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1", "--top", "2"]) == 0
    out = capsys.readouterr().out
    assert "sweep cli: 4 rows, 2 units" in out and "best under-actuated" in out
    df = load(tmp_path / "o")
    assert len(df) == 4 and np.isfinite(df.fully_actuated).all()
    # One worker: on a multi-core machine its tasks are populations of units (the batch
    # path); each row is still its own design's, as the reference engine counts it.
    for row in df.itertuples():
        ref = evaluate(HandDesign(Pr=row.pr, l=row.l), [ManipulationParams(Kr=row.kr, Tr=row.tr)], get_grid("tiny"),
                       engine="numpy", detail=False)[0]  # fmt: skip
        assert (row.kinematic, row.under_actuated) == (ref.kinematic, ref.under_actuated)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--workers", "0"], "argument --workers: 0 is outside the allowed range [1, inf)"),
        (["--workers", "two"], "argument --workers: 'two' is not a whole number"),
    ],
)
def test_cli_sweep_bad_workers(tmp_path, capsys, argv, needle):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(SHIPPED["paper-stiffness"]), "--out", str(tmp_path / "o"), *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
