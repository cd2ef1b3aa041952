"""Sweeps: rows equal single runs; resume after interruption; Dask equals local; bad files."""

import json
import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from helpers import rrd_scalars

from ftctrl import cli, runner, sweep
from ftctrl.outputs import MARKER

SWEEP = """\
name: small
base: {base}
set: {{duration: 2.0, control_dt: 1.0e-3}}
batch: 3
axes:
  - grid: {{controller.name: [anftsmc, defoort2016]}}
  - list: [{{initial.x: 1.0, initial.y: 1.0}}, {{initial.x: 10.0, initial.y: -5.0}}, {{initial.x: 0.1, initial.y: 0.0}},
           {{initial.x: 3.0, initial.y: 3.0, initial.theta: -0.7}}]
"""


@pytest.fixture
def sweep_file(tmp_path):
    from ftctrl.resources import bundled_scenarios

    p = tmp_path / "small.yaml"
    p.write_text(SWEEP.format(base=bundled_scenarios()["paper_case1_anftsmc"]))
    return p


def table(path):
    t = pq.read_table(path).to_pylist()
    return sorted(t, key=lambda r: (r["index"], r["plant"]))


def test_expansion_ids_and_labels(sweep_file):
    sw = sweep.load(sweep_file)
    assert len(sw.runs) == 8 and len({r.run_id for r in sw.runs}) == 8
    assert sw.runs[0].labels == {"controller.name": "anftsmc", "initial.x": 1.0, "initial.y": 1.0}
    assert sweep.load(sweep_file).runs[5].run_id == sw.runs[5].run_id  # stable
    tasks = sweep.plan(sw, list(sw.runs))
    assert sorted(len(t) for t in tasks) == [1, 1, 3, 3]  # batches of <= 3 members per controller


def test_sweep_rows_equal_members_run_one_by_one(sweep_file, tmp_path):
    sw = sweep.load(sweep_file)
    out = tmp_path / "out"
    sweep.execute(sw, out)
    rows = table(out / "results.parquet")
    assert len(rows) == 8
    for r, row in zip(sw.runs, rows):
        single = runner.run_ideal(r.scenario)
        assert row["run_id"] == r.run_id and row["status"] == single.status
        for k, v in single.metrics.items():
            got = row[k]
            if v is None or isinstance(v, bool):
                assert got == v, k
            elif k.startswith(("settling_time", "sigma_reaching")):
                assert got == pytest.approx(v, abs=2e-3), k  # within two samples
            elif k.startswith("tv_"):
                assert got == pytest.approx(v, rel=1e-2), k  # chattering itself: a few flips apart
            else:
                # numpy's pow differs from Python's by an ulp in ~5 % of calls; on the sliding
                # manifold that flips a few sign() decisions, so the batched rows agree with the
                # scalar runs to the chattering level (1e-4), not to rounding
                assert got == pytest.approx(v, rel=1e-4, abs=1e-9), k
        assert row["final.x"] == pytest.approx(single.trajectory.final["x"], rel=1e-4, abs=1e-6)


def test_resume_after_interruption_skips_finished_runs(sweep_file, tmp_path, capsys):
    sw = sweep.load(sweep_file)
    ref = tmp_path / "ref"
    sweep.execute(sw, ref)
    out = tmp_path / "out"
    sweep.execute(sw, out, stop_after=1)  # interrupted after the first task
    done = {p.stem for p in (out / "runs").glob("*.json")}
    assert 0 < len(done) < 8
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    counts = sweep.execute(sw, out)
    assert counts["skipped"] == len(done)
    for name, mtime in before.items():  # finished runs were not run again
        assert (out / "runs" / name).stat().st_mtime_ns == mtime
    assert table(out / "results.parquet") == table(ref / "results.parquet")
    assert [p.name for p in out.glob(".*")] == [MARKER]  # no temporary files left, only ftctrl's marker
    assert "resuming" in capsys.readouterr().err


def test_dask_local_cluster_matches_local(sweep_file, tmp_path):
    pytest.importorskip("distributed")
    sw = sweep.load(sweep_file)
    sweep.execute(sw, tmp_path / "local")
    sweep.execute(sw, tmp_path / "dask", executor="dask", workers=2)
    assert table(tmp_path / "dask" / "results.parquet") == table(tmp_path / "local" / "results.parquet")


def test_physics_members_run_singly_with_comparison(tmp_path):
    p = tmp_path / "phys.yaml"
    p.write_text("name: phys\nbase: physics_side_push\nset: {duration: 1.0}\naxes:\n  - grid: {mujoco.friction: [1.0, 0.3]}\n")
    out = tmp_path / "o"
    assert cli.main(["sweep", str(p), "--out", str(out)]) == 0
    rows = table(out / "results.parquet")
    expected = [("ideal", 1.0), ("mujoco", 1.0), ("ideal", 0.3), ("mujoco", 0.3)]
    assert [(r["plant"], r["mujoco.friction"]) for r in rows] == expected
    assert all(r["comparison.max_position_deviation"] is not None for r in rows)
    single = runner.run(sweep.load(p).runs[1].scenario)[1]
    assert rows[3]["peak_torque"] == pytest.approx(single.metrics["peak_torque"])
    assert math.isfinite(rows[1]["rms_slip_lateral"])


BAD = {
    "not_mapping": ("- 1\n", "<top level>"),
    "unknown_key": ("name: s\nbase: minimal\nfoo: 1\n", "foo: unknown key"),
    "no_base": ("name: s\n", "base"),
    "missing_base": ("name: s\nbase: nowhere.yaml\n", "base: expected an existing scenario"),
    "bad_axis": ("name: s\nbase: minimal\naxes: [{cube: {a: [1]}}]\n", "axes.0"),
    "empty_grid": ("name: s\nbase: minimal\naxes: [{grid: {initial.x: []}}]\n", "axes.0.grid.initial.x"),
    "bad_value": ("name: s\nbase: minimal\naxes: [{grid: {controller.gains.K2: [1.0, -1.0]}}]\n", "controller.gains.K2"),
    "bad_key": ("name: s\nbase: minimal\naxes: [{grid: {controller.gainz.K2: [1.0]}}]\n", "controller.gainz"),
    "bad_dist": ("name: s\nbase: minimal\naxes: [{random: {n: 3, keys: {initial.x: {beta: [1, 2]}}}}]\n", "initial.x"),
    "bad_batch": ("name: s\nbase: minimal\nbatch: 0\n", "batch"),
    "uniform_low_above_high": ("name: s\nbase: minimal\naxes: [{random: {n: 3, keys: {initial.x: {uniform: [2, 1]}}}}]\n",
                               "initial.x.uniform: expected [lo, hi] with lo <= hi"),
    "normal_negative_std": ("name: s\nbase: minimal\naxes: [{random: {n: 3, keys: {initial.x: {normal: [1, -0.5]}}}}]\n",
                            "initial.x.normal: expected [mean, std] with std >= 0"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_sweep_files(case, tmp_path, capsys):
    text, expect = BAD[case]
    p = tmp_path / f"{case}.yaml"
    p.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["sweep", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(p) in err[0] and expect in err[0], err
    assert not out.exists()


def test_sweep_json_records_expansion(sweep_file, tmp_path):
    sw = sweep.load(sweep_file)
    sweep.execute(sw, tmp_path / "o")
    meta = json.loads((tmp_path / "o" / "sweep.json").read_text())
    assert meta["n_runs"] == 8 and [r["run_id"] for r in meta["runs"]] == [r.run_id for r in sw.runs]


def _rrd_series(path):
    """{entity: {run index: value}} for the Scalars on the ``run`` timeline, and all entity paths."""
    reader, series, paths = rrd_scalars(path, "run")
    return reader, {k: dict(zip(idx.tolist(), v.tolist())) for k, (idx, v) in series.items()}, paths


def test_sweep_recording_matches_results_table_and_resumes(sweep_file, tmp_path, capsys):
    # interrupted, then resumed with --rerun: the recording holds every run (the finished ones
    # logged first), and each logged metric equals its row in results.parquet
    longer = tmp_path / "longer.yaml"  # 7 s without disturbance: the Defoort runs settle, ANFTSMC not
    longer.write_text(sweep_file.read_text().replace("duration: 2.0", "duration: 7.0, disturbance.preset: none"))
    sw = sweep.load(longer)
    out = tmp_path / "out"
    sweep.execute(sw, out, stop_after=1)
    rrd = tmp_path / "sweep.rrd"
    assert cli.main(["sweep", str(longer), "--out", str(out), "--rerun", f"save:{rrd}"]) == 0
    assert f"wrote rerun recording {rrd}" in capsys.readouterr().out
    reader, series, paths = _rrd_series(rrd)
    rows = table(out / "results.parquet")
    # one series per plant and controller (the categorical axis)
    for p in ("/sweep/initial/ideal/anftsmc", "/sweep/initial/ideal/defoort2016", "/sweep/settling/ideal/defoort2016/runs",
              "/sweep/settling/ideal/defoort2016/bound", "/docs/sweep", "/sweep/metrics/energy/ideal/anftsmc"):
        assert p in paths, p
    assert any(r["settling_time"] is not None for r in rows) and any(r["settling_time"] is None for r in rows)
    logged = {}
    for name in ("anftsmc", "defoort2016"):
        logged.update(series[f"/sweep/metrics/energy/ideal/{name}"])
    assert sorted(logged) == [r["index"] for r in rows] == list(range(8))
    for r in rows:
        s = f"ideal/{r['controller.name']}"
        assert series[f"/sweep/metrics/energy/{s}"][r["index"]] == pytest.approx(r["energy"], rel=1e-12)
        st = series.get(f"/sweep/metrics/settling_time/{s}", {}).get(r["index"])
        assert (st is None) == (r["settling_time"] is None)
        if st is not None:
            assert st == pytest.approx(r["settling_time"], rel=1e-12)
    (bp,) = reader.blueprints()
    assert sum(ch.entity_path.startswith("/view/") for ch in reader.stream(store=bp)) >= 4


def test_sweep_rerun_bad_mode_is_bad_input(sweep_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["sweep", str(sweep_file), "--out", str(out), "--rerun", "sav:x.rrd"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--rerun" in err[0]
    assert not out.exists()


def test_disturbance_and_model_axes_are_batched_and_equal_single_runs(tmp_path):
    # ideal: members differing in disturbance amplitude and phase share one batch (a per-member
    # disturbance); physics: friction and payload too (a per-member model); rows equal the
    # members run one by one
    base = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "robustness_base.yaml"
    p = tmp_path / "mc.yaml"
    p.write_text(
        f"name: mc\nbase: {base}\nset: {{duration: 1.5}}\naxes:\n"
        "  - grid: {plant: [ideal, mujoco]}\n"
        "  - random: {n: 3, seed: 4, keys: {disturbance.D0.0.amplitude: {uniform: [0.0, 0.05]},"
        " disturbance.D1.0.phase: {uniform: [0.0, 6.28]}, mujoco.friction: {uniform: [0.4, 1.0]},"
        " mujoco.payload_mass: {uniform: [1.0, 20.0]}}}\n"
    )
    sw = sweep.load(p)
    tasks = sweep.plan(sw, list(sw.runs))
    assert sorted(len(t) for t in tasks) == [3, 3]  # one batch per plant
    out = tmp_path / "o"
    sweep.execute(sw, out)
    rows = table(out / "results.parquet")
    for r, row in zip(sw.runs, rows):
        single = runner.run(r.scenario)[0]
        assert row["status"] == single.status
        for k in ("energy", "iae", "peak_u1", "d0_bar", "fixed_time_bound"):
            assert row[k] == pytest.approx(single.metrics[k], rel=1e-6, abs=1e-9), (row["plant"], k)
        if row["plant"] == "mujoco":
            assert row["rms_slip_lateral"] == pytest.approx(single.metrics["rms_slip_lateral"], rel=1e-6)
        assert row["final.x"] == pytest.approx(single.trajectory.final["x"], rel=1e-6, abs=1e-9)


def test_spread_gives_every_worker_a_task_and_keeps_members(sweep_file):
    sw = sweep.load(sweep_file)
    tasks = sweep.plan(sw, list(sw.runs))
    for workers in (1, 2, 5, 8, 20):
        out = sweep.spread(tasks, workers)
        assert len(out) >= min(workers, len(sw.runs))
        assert sorted(r.index for t in out for r in t) == sorted(r.index for t in tasks for r in t)
        for t in out:  # a split batch stays one controller's runs
            assert len({r.scenario.controller.name for r in t}) == 1
