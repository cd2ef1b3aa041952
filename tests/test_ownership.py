"""Ownership that cannot be forged, output folders that cannot be redirected, and one writer per
output (issue 17, sections 1-2; ftctrl/outputs/). Every case uses real files and links and
checks the victims' bytes afterwards."""

import hashlib
import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from ftctrl import cli, outputs
from ftctrl.outputs import LOCK, MARKER

SHORT = ["--set", "duration=0.2", "--set", "control_dt=1.0e-3"]
VICTIM = b"a user's own bytes \x00\xff: ftctrl must not touch these\n"


def run(*argv):
    return cli.main(["run", "minimal", *SHORT, *argv])


def err_lines(capsys) -> list[str]:
    return [x for x in capsys.readouterr().err.strip().splitlines() if x and not x.startswith("warning:")]


def victims(tmp_path: Path) -> dict[str, Path]:
    """A user's file beside the output, one elsewhere (absolute), and an empty directory."""
    (tmp_path / "elsewhere").mkdir()
    files = {"near": tmp_path / "victim.txt", "far": tmp_path / "elsewhere" / "far.txt"}
    for p in files.values():
        p.write_bytes(VICTIM)
    empty = tmp_path / "elsewhere" / "empty_dir"
    empty.mkdir()
    return {**files, "empty": empty}


def forge(out: Path, extra_files: dict, extra_dirs: list[str] = (), fmt: int | None = None) -> None:
    m = json.loads((out / MARKER).read_text())
    if fmt == 1:  # the old format's plain list, as the repro wrote it
        m["ftctrl_output"] = 1
        m["files"] = sorted(m["files"]) + sorted(extra_files)
    else:
        m["files"].update(extra_files)
    m["dirs"] = m["dirs"] + list(extra_dirs)
    (out / MARKER).write_text(json.dumps(m))


def sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


# --- 1. a forged marker -----------------------------------------------------------------------


@pytest.mark.parametrize("fmt", [1, 2])
def test_forged_marker_entries_outside_the_output_delete_nothing(tmp_path, capsys, fmt):
    v = victims(tmp_path)
    out = tmp_path / "out"
    assert run("--out", str(out)) == 0
    entry = {"size": len(VICTIM), "sha256": hashlib.sha256(VICTIM).hexdigest()}  # even the right hash
    forge(out, {"../victim.txt": entry, str(v["far"]): entry}, [str(v["empty"])], fmt=fmt)
    capsys.readouterr()
    assert run("--out", str(out)) == 2  # the marker is not trusted: the directory is not ftctrl's
    (line,) = err_lines(capsys)
    assert "holds files ftctrl did not write" in line and "Traceback" not in line
    assert v["near"].read_bytes() == VICTIM and v["far"].read_bytes() == VICTIM and v["empty"].is_dir()
    # even with --overwrite nothing outside is touched: the entries are ignored with the marker
    assert run("--out", str(out), "--overwrite") == 0
    assert v["near"].read_bytes() == VICTIM and v["far"].read_bytes() == VICTIM and v["empty"].is_dir()
    assert (out / "summary.json").is_file()


@pytest.mark.parametrize("bad", ["../x", "/etc/passwd", "a/../../x", "./summary.json", "a//b", "", ".ftctrl-lock",
                                 "ideal/./timeseries.parquet", "a\\..\\b"])
def test_marker_paths_must_be_relative_and_normalised(tmp_path, bad):
    out = tmp_path / "out"
    assert run("--out", str(out)) == 0
    forge(out, {bad: None})
    with pytest.raises(outputs.ConfigError, match="holds files ftctrl did not write"):
        outputs.claim(out, "run")
    assert not outputs.valid_rel(bad)


def test_valid_names_pass():
    assert all(outputs.valid_rel(r) for r in ["summary.json", "ideal/timeseries.parquet", "runs/a.b/c..d", "x.ftctrl-lock"])


# --- 1. a symlinked folder inside an owned output -------------------------------------------------


def test_symlinked_plant_folder_is_never_written_or_emptied(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", "physics_side_push", "--set", "duration=0.05", "--plant", "both", "--out", str(out)]) in (0, 1)
    user = tmp_path / "user_folder"
    user.mkdir()
    (user / "timeseries.parquet").write_bytes(VICTIM)
    (user / "notes.txt").write_bytes(VICTIM)
    import shutil

    shutil.rmtree(out / "mujoco")
    (out / "mujoco").symlink_to(user, target_is_directory=True)
    capsys.readouterr()
    # an ideal-only rerun would "remove its stale file" mujoco/timeseries.parquet: refused instead
    assert run("--out", str(out)) == 2
    (line,) = err_lines(capsys)
    assert "holds files ftctrl did not write" in line
    assert (user / "timeseries.parquet").read_bytes() == VICTIM and (user / "notes.txt").read_bytes() == VICTIM
    # with --overwrite ftctrl writes its own files, but never through the link
    assert cli.main(["run", "physics_side_push", "--set", "duration=0.05", "--plant", "both", "--out", str(out),
                     "--overwrite"]) == 2
    (line,) = err_lines(capsys)
    assert "mujoco is a symbolic link ftctrl did not make" in line
    assert (user / "timeseries.parquet").read_bytes() == VICTIM and sorted(p.name for p in user.iterdir()) == [
        "notes.txt", "timeseries.parquet"]
    assert (out / "mujoco").is_symlink()


def test_link_planted_after_claim_is_not_followed(tmp_path):
    """The checks are made on directory descriptors at write time, not only before the run."""
    out = tmp_path / "out"
    user = tmp_path / "user"
    user.mkdir()
    (user / "x.parquet").write_bytes(VICTIM)
    with outputs.claim(out, "run") as od:
        stage = od.stage()
        (stage / "sub").mkdir()
        (stage / "sub" / "x.parquet").write_bytes(b"ftctrl's")
        (out / "sub").symlink_to(user, target_is_directory=True)  # planted between the checks and the move
        with pytest.raises(outputs.ConfigError, match="sub is a symbolic link ftctrl did not make"):
            od.commit(stage)
    assert (user / "x.parquet").read_bytes() == VICTIM


# --- 1. files that are no longer what ftctrl wrote ------------------------------------------------


def test_changed_file_is_neither_replaced_nor_removed(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", "physics_side_push", "--set", "duration=0.05", "--plant", "both", "--out", str(out)]) in (0, 1)
    ts = out / "ideal" / "timeseries.parquet"
    edited = ts.read_bytes()[:-1] + b"!"  # same size, other bytes: only the hash tells
    ts.write_bytes(edited)
    capsys.readouterr()
    assert run("--out", str(out)) == 2  # would replace ideal/timeseries.parquet
    (line,) = err_lines(capsys)
    assert "ideal/timeseries.parquet changed since ftctrl wrote it" in line and "--overwrite" in line
    assert ts.read_bytes() == edited
    # a stale file that changed is left alone, with one line saying so
    mj = out / "mujoco" / "timeseries.parquet"
    mj.write_bytes(VICTIM)
    ts.unlink()
    assert run("--out", str(out)) == 0  # ideal only: mujoco's file is stale
    lines = err_lines(capsys)
    assert [x for x in lines if "left mujoco/timeseries.parquet alone" in x and x.startswith("note:")]
    assert mj.read_bytes() == VICTIM
    m = json.loads((out / MARKER).read_text())
    assert "mujoco/timeseries.parquet" not in m["files"]  # no longer claimed
    assert m["files"]["ideal/timeseries.parquet"] == {"size": ts.stat().st_size, "sha256": sha(ts)}


def test_marker_records_size_and_hash_of_every_file(tmp_path):
    out = tmp_path / "out"
    assert run("--out", str(out), "--rerun", "save") == 0
    m = json.loads((out / MARKER).read_text())
    assert m["ftctrl_output"] == outputs.MARKER_FORMAT
    assert set(m["files"]) == {"summary.json", "ideal/timeseries.parquet", "recording.rrd"}
    for rel, e in m["files"].items():
        assert e == {"size": (out / rel).stat().st_size, "sha256": sha(out / rel)}, rel
    assert not (out / LOCK).exists()  # the lock's pid file goes with the lock


def test_a_recording_rewritten_run_after_run_is_sealed_each_time(tmp_path):
    """A file ftctrl writes directly (the recording) gets its new hash each time, so a third run
    into the same directory is not refused as 'changed' (found by benchmarks/ownership.py)."""
    out = tmp_path / "out"
    for i in range(3):
        argv = ["--set", f"initial.x={1.0 + 0.1 * i}"]
        assert run("--out", str(out), "--rerun", "save", *argv, *(["--overwrite"] if i == 1 else [])) == 0
        m = json.loads((out / MARKER).read_text())
        rec = out / "recording.rrd"
        assert m["files"]["recording.rrd"] == {"size": rec.stat().st_size, "sha256": sha(rec)}


# --- 1. the same for gap, sweep, report and plot outputs ----------------------------------------


def _sweep_file(tmp_path: Path, timeseries: bool = True) -> Path:
    sw = tmp_path / "s.yaml"
    sw.write_text("name: s\nbase: minimal\nset: {duration: 0.2, control_dt: 1.0e-3}\n"
                  f"timeseries: {str(timeseries).lower()}\n"
                  "axes: [{list: [{initial.x: 1.0}, {initial.x: 2.0}, {initial.x: 0.5}]}]\n")
    return sw


def test_sweep_runs_folder_as_a_link_is_refused_and_its_files_kept(tmp_path, capsys):
    v = victims(tmp_path)
    sw = _sweep_file(tmp_path)
    out = tmp_path / "sw"
    assert cli.main(["sweep", str(sw), "--out", str(out), "-q"]) == 0
    m = json.loads((out / MARKER).read_text())
    assert any(r.endswith(".parquet") and r.startswith("runs/") for r in m["files"])  # time series owned with hashes
    user = tmp_path / "user_runs"
    (out / "runs").rename(user)
    (out / "runs").symlink_to(user, target_is_directory=True)
    before = {p.name: p.read_bytes() for p in user.iterdir() if p.is_file()}
    capsys.readouterr()
    assert cli.main(["sweep", str(sw), "--out", str(out), "-q"]) == 2
    assert "holds files ftctrl did not write" in err_lines(capsys)[0]
    assert cli.main(["sweep", str(sw), "--out", str(out), "-q", "--overwrite"]) == 2
    assert "runs is a symbolic link ftctrl did not make" in err_lines(capsys)[0]
    assert {p.name: p.read_bytes() for p in user.iterdir() if p.is_file()} == before
    # a forged marker entry pointing outside
    out2 = tmp_path / "sw2"
    assert cli.main(["sweep", str(sw), "--out", str(out2), "-q"]) == 0
    forge(out2, {"../victim.txt": None}, [str(v["empty"])])
    assert cli.main(["sweep", str(sw), "--out", str(out2), "-q"]) == 2
    assert v["near"].read_bytes() == VICTIM and v["empty"].is_dir()


def test_gap_rungs_folder_as_a_link_is_refused(tmp_path, capsys):
    out = tmp_path / "gap"
    ladder = tmp_path / "l.yaml"
    ladder.write_text("name: l\nrungs:\n  - {name: a, plant: ideal, set: {ideal.model: unicycle}}\n")
    argv = ["gap", "minimal", "--ladder", str(ladder), *SHORT, "--out", str(out)]
    assert cli.main(argv) == 0
    user = tmp_path / "user"
    (out / "rungs").rename(user)
    (out / "rungs").symlink_to(user, target_is_directory=True)
    data = (user / "a" / "timeseries.parquet").read_bytes()
    capsys.readouterr()
    assert cli.main(argv) == 2
    assert cli.main([*argv, "--overwrite"]) == 2
    assert "rungs is a symbolic link ftctrl did not make" in err_lines(capsys)[-1]
    assert (user / "a" / "timeseries.parquet").read_bytes() == data


@pytest.mark.parametrize("fmt", [1, 2])
def test_report_refuses_a_forged_report_marker_before_any_work(tmp_path, capsys, fmt):
    v = victims(tmp_path)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "REPORT.md").write_bytes(VICTIM)
    files = {"REPORT.md": {"size": len(VICTIM), "sha256": hashlib.sha256(VICTIM).hexdigest()},
             "../victim.txt": None, str(v["far"]): None}
    marker = {"ftctrl_output": fmt, "kind": "report", "dirs": [str(v["empty"])],
              "files": files if fmt == 2 else sorted(files)}
    (out / MARKER).write_text(json.dumps(marker))
    t0 = time.perf_counter()
    assert cli.main(["report", "paper", "--quick", "--out", str(out), "-q"]) == 2
    assert time.perf_counter() - t0 < 60  # refused at the claim, before the report's runs
    assert "holds files ftctrl did not write" in err_lines(capsys)[0]
    assert (out / "REPORT.md").read_bytes() == VICTIM and v["near"].read_bytes() == VICTIM
    assert v["far"].read_bytes() == VICTIM and v["empty"].is_dir()


def test_plot_leaves_a_changed_figure_and_refuses_a_forged_marker(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    v = victims(tmp_path)
    res = tmp_path / "res"
    assert run("--out", str(res)) == 0
    assert cli.main(["plot", str(res)]) == 0
    fig = sorted((res / "figures").glob("*.png"))[0]
    fig.write_bytes(VICTIM)
    capsys.readouterr()
    assert cli.main(["plot", str(res)]) == 2
    assert f"{fig.name} changed since ftctrl wrote it" in err_lines(capsys)[0]
    assert fig.read_bytes() == VICTIM
    forge(res / "figures", {"../../victim.txt": None})
    assert cli.main(["plot", str(res)]) == 2
    assert v["near"].read_bytes() == VICTIM and fig.read_bytes() == VICTIM


# --- 2. two writers, one output -------------------------------------------------------------------


def test_second_writer_is_refused_before_it_runs_naming_the_holder(tmp_path, capsys):
    out = tmp_path / "out"
    with outputs.claim(out, "run"):
        assert (out / LOCK).read_text() == f"ftctrl pid {os.getpid()}\n"
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "ftctrl", "run", "minimal", *SHORT, "--out", str(out)],
                              capture_output=True, text=True)
        assert proc.returncode == 2 and proc.stdout == ""  # before the run: no table
        assert proc.stderr.splitlines()[-1] + "\n" == (f"error: --out {out} is in use by another ftctrl (pid {os.getpid()}); "
                               "wait for it to finish or choose another --out\n")
        assert all(x.startswith("warning:") for x in proc.stderr.splitlines()[:-1])
        assert time.perf_counter() - t0 < 60
    assert not (out / "summary.json").exists()
    assert run("--out", str(out)) == 0  # free again once the holder is done


def test_two_runs_started_together_never_both_write(tmp_path):
    scn = tmp_path / "s.yaml"
    scn.write_text(textwrap.dedent("""\
        name: s
        duration: 1.0
        control_dt: 1.0e-4
        initial: {x: 1.0, y: 1.0, theta: 0.4}
        """))
    for trial in range(4):
        out = tmp_path / f"out{trial}"
        cmd = [sys.executable, "-m", "ftctrl", "run", str(scn), "--out", str(out), "-q"]
        procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
        res = [(p.wait(), *p.communicate()) for p in procs]
        codes = sorted(r[0] for r in res)
        assert codes in ([0, 0], [0, 2]), res
        for rc, _, err in res:
            if rc == 2:
                assert "is in use by another ftctrl (pid " in err and err.count("\n") == 1, err
        m = json.loads((out / MARKER).read_text())
        for rel, e in m["files"].items():  # whatever the order, the output is one writer's, consistent
            assert e == {"size": (out / rel).stat().st_size, "sha256": sha(out / rel)}
        assert not (out / LOCK).exists()


def test_sweep_resumed_by_two_processes_loses_and_duplicates_no_run(tmp_path):
    sw = tmp_path / "s.yaml"
    sw.write_text("name: s\nbase: minimal\nset: {duration: 1.0, control_dt: 1.0e-4}\n"
                  "axes: [{grid: {initial.x: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]}}]\n")
    out = tmp_path / "sw"
    from ftctrl import sweep

    spec = sweep.load(sw)
    sweep.execute(spec, out, stop_after=1, progress=_Quiet())
    cmd = [sys.executable, "-m", "ftctrl", "sweep", str(sw), "--out", str(out), "-q"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    res = [(p.wait(), *p.communicate()) for p in procs]
    assert sorted(r[0] for r in res) in ([0, 0], [0, 2]), res
    ids = pq.read_table(out / "results.parquet").column("run_id").to_pylist()
    assert sorted(ids) == sorted(r.run_id for r in spec.runs)  # each run exactly once


class _Quiet:
    def advance(self, *a):
        pass

    def finish(self):
        pass
