"""A user's files are safe: ftctrl writes only into directories it owns and replaces only files
it wrote (ftctrl/outputs/). Every case uses real files and checks their bytes afterwards."""

import json
import os
import socket
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ftctrl import cli, outputs
from ftctrl.outputs import MARKER

SHORT = ["--set", "duration=0.2", "--set", "control_dt=1.0e-3"]
USER_BYTES = b"my notes \x00\xff do not touch\n"


def run(*argv):
    return cli.main(["run", "minimal", *SHORT, *argv])


def one_error_line(capsys) -> str:
    err = [x for x in capsys.readouterr().err.strip().splitlines() if not x.startswith("warning:")]
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


def tree(d: Path) -> dict:
    """Every file under ``d`` with its bytes (links as their target text)."""
    out = {}
    for p in sorted(d.rglob("*")):
        rel = p.relative_to(d).as_posix()
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_file():
            out[rel] = p.read_bytes()
        else:
            out[rel] = "dir"
    return out


def test_out_that_is_a_file_is_refused_and_untouched(tmp_path, capsys):
    f = tmp_path / "f.txt"
    f.write_bytes(USER_BYTES)
    assert run("--out", str(f)) == 2
    line = one_error_line(capsys)
    assert f"--out {f}" in line and "a regular file" in line
    assert f.read_bytes() == USER_BYTES and f.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_out_that_is_a_device_fifo_socket_or_link_to_one_is_refused(tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    target = tmp_path / "target.txt"
    target.write_bytes(USER_BYTES)
    link = tmp_path / "link"
    link.symlink_to(target)
    broken = tmp_path / "broken"
    broken.symlink_to(tmp_path / "nowhere")
    try:
        cases = {"/dev/null": "character device", str(fifo): "FIFO", str(sock_path): "socket",
                 str(link): "symbolic link to a regular file", str(broken): "broken symbolic link"}
        for path, words in cases.items():
            assert run("--out", path) == 2, path
            line = one_error_line(capsys)
            assert f"--out {path}" in line and words in line
        assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
        assert stat.S_ISFIFO(os.stat(fifo).st_mode) and stat.S_ISSOCK(os.stat(sock_path).st_mode)
        assert link.is_symlink() and target.read_bytes() == USER_BYTES
        assert broken.is_symlink() and not (tmp_path / "nowhere").exists()
    finally:
        sock.close()


def test_foreign_directory_is_refused_then_overwrite_keeps_other_files(tmp_path, capsys):
    d = tmp_path / "d"
    d.mkdir()
    (d / "notes.txt").write_bytes(USER_BYTES)
    (d / "sub").mkdir()
    (d / "sub" / "data.csv").write_bytes(USER_BYTES)
    before = tree(d)
    assert run("--out", str(d)) == 2
    line = one_error_line(capsys)
    assert line == (f"error: --out {d}: exists and holds files ftctrl did not write (notes.txt, sub); "
                    "choose another --out or pass --overwrite")
    assert tree(d) == before  # not even a marker
    assert run("--out", str(d), "--overwrite") == 0
    assert (d / "notes.txt").read_bytes() == USER_BYTES and (d / "sub" / "data.csv").read_bytes() == USER_BYTES
    assert json.loads((d / "summary.json").read_text())["scenario_name"] == "minimal"
    assert run("--out", str(d)) == 0  # marked now: ftctrl replaces only its own files
    assert (d / "notes.txt").read_bytes() == USER_BYTES and (d / "sub" / "data.csv").read_bytes() == USER_BYTES


def test_rerun_keeps_user_files_and_figures_and_removes_only_its_stale_files(tmp_path, capsys):
    d = tmp_path / "res"
    assert cli.main(["run", "physics_side_push", "--set", "duration=0.2", "--plant", "both", "--out", str(d)]) in (0, 1)
    assert cli.main(["plot", str(d)]) == 0
    (d / "notes.txt").write_bytes(USER_BYTES)  # a user's file inside ftctrl's directory
    (d / "mujoco" / "mine.txt").write_bytes(USER_BYTES)
    figures = tree(d / "figures")
    assert run("--out", str(d)) == 0  # ideal only now
    assert (d / "notes.txt").read_bytes() == USER_BYTES
    assert (d / "mujoco" / "mine.txt").read_bytes() == USER_BYTES
    assert not (d / "mujoco" / "timeseries.parquet").exists()  # ftctrl's own stale file is gone
    assert tree(d / "figures") == figures  # ftctrl plot's figures are not run's to delete
    summary = json.loads((d / "summary.json").read_text())
    assert [r["plant"] for r in summary["runs"]] == ["ideal"]
    assert not [p for p in d.iterdir() if p.name.startswith(".ftctrl-") and p.name != MARKER]


def test_collision_with_a_user_file_of_ftctrls_name_is_refused_before_the_run(tmp_path, capsys):
    d = tmp_path / "d"
    assert run("--out", str(d)) == 0
    (d / "ideal" / "timeseries.parquet").unlink()
    (d / "ideal" / "timeseries.parquet").symlink_to(tmp_path / "elsewhere.parquet")
    (tmp_path / "elsewhere.parquet").write_bytes(USER_BYTES)
    assert run("--out", str(d)) == 2
    line = one_error_line(capsys)
    assert "ideal/timeseries.parquet is a symbolic link ftctrl did not make" in line
    assert capsys.readouterr().out == ""  # refused before the run: no table
    assert (tmp_path / "elsewhere.parquet").read_bytes() == USER_BYTES


@pytest.mark.parametrize("name", [".", "..", "a/b", ".hidden", "x" * 101, "white space", "''"])
def test_names_are_checked_like_file_names(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    results = tmp_path / "results"
    results.mkdir()
    (results / "keep.txt").write_bytes(USER_BYTES)
    assert cli.main(["run", "minimal", *SHORT, "--set", f"name={name}"]) == 2
    line = one_error_line(capsys)
    assert "name:" in line and "starting with a letter or digit" in line
    assert tree(results) == {"keep.txt": USER_BYTES}


def test_sweep_name_is_checked(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text("name: ..\nbase: minimal\naxes: [{list: [{initial.x: 1.0}]}]\n")
    assert cli.main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "name:" in one_error_line(capsys)
    assert not (tmp_path / "o").exists()


def test_unwritable_out_is_found_before_the_run_naming_the_given_path(tmp_path, capsys):
    f = tmp_path / "f.txt"
    f.write_bytes(USER_BYTES)
    for out in (str(f / "sub"), "/sys/ftctrl-test-out"):
        t0 = time.monotonic()
        assert run("--out", out) == 2
        line = one_error_line(capsys)
        assert line.startswith(f"error: --out {out}: cannot be created") and "choose another --out" in line
        assert time.monotonic() - t0 < 5
        assert capsys.readouterr().out == ""
    assert f.read_bytes() == USER_BYTES
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_is_refused(tmp_path, capsys):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        assert run("--out", str(d / "out")) == 2
        assert "cannot be created" in one_error_line(capsys)
    finally:
        d.chmod(0o700)


def test_symlink_to_a_directory_is_followed_and_kept(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    assert run("--out", str(link)) == 0
    assert link.is_symlink() and (real / "summary.json").is_file()
    assert run("--out", str(link)) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)


def test_failure_while_writing_leaves_no_staging_and_the_old_results(tmp_path, monkeypatch, capsys):
    d = tmp_path / "d"
    assert run("--out", str(d)) == 0
    before = tree(d)

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    import ftctrl.results

    monkeypatch.setattr(ftctrl.results.pq, "write_table", boom)
    assert run("--out", str(d)) == 2
    assert "No space left on device" in one_error_line(capsys)
    assert tree(d) == before  # old results intact, no staging directory


def test_interrupted_run_in_a_new_directory_leaves_nothing(tmp_path, monkeypatch, capsys):
    import ftctrl.runner

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(ftctrl.runner, "run", interrupted)
    out = tmp_path / "a" / "b"
    assert run("--out", str(out)) == 130
    assert list(tmp_path.iterdir()) == []  # the directories claim() made are gone again


def test_recording_inside_the_output_survives_and_a_stale_one_goes(tmp_path, capsys):
    d = tmp_path / "res"
    assert run("--out", str(d), "--rerun", "save") == 0
    assert (d / "recording.rrd").stat().st_size > 1000
    mine = d / "mine.rrd"
    assert run("--out", str(d), "--rerun", f"save:{mine}") == 0
    out = capsys.readouterr().out
    assert f"wrote rerun recording {mine}" in out
    assert mine.stat().st_size > 1000 and mine.read_bytes()[:4] == (d / "mine.rrd").read_bytes()[:4]
    assert not (d / "recording.rrd").exists()  # ftctrl's own recording of the earlier run
    import rerun as rr

    assert any(ch.entity_path.startswith("/world") for ch in rr.chunk.RrdReader(str(mine)).stream())


def test_recording_outside_the_output_never_replaces_an_existing_file(tmp_path, capsys):
    f = tmp_path / "precious.rrd"
    f.write_bytes(USER_BYTES)
    assert run("--out", str(tmp_path / "o"), "--rerun", f"save:{f}") == 2
    assert "exists and ftctrl will not replace a file outside its output directory" in one_error_line(capsys)
    assert f.read_bytes() == USER_BYTES and not (tmp_path / "o").exists()
    assert run("--out", str(tmp_path / "o"), "--rerun", f"save:{f}", "--overwrite") == 0
    assert f.read_bytes() != USER_BYTES


def test_sweep_plot_and_report_refuse_foreign_directories(tmp_path, capsys):
    d = tmp_path / "d"
    d.mkdir()
    (d / "notes.txt").write_bytes(USER_BYTES)
    sw = tmp_path / "s.yaml"
    sw.write_text("name: s\nbase: minimal\nset: {duration: 0.2, control_dt: 1.0e-3}\naxes: [{list: [{initial.x: 1.0}]}]\n")
    assert cli.main(["sweep", str(sw), "--out", str(d)]) == 2
    assert "holds files ftctrl did not write (notes.txt)" in one_error_line(capsys)
    assert cli.main(["report", "paper", "--quick", "--out", str(d)]) == 2
    assert "holds files ftctrl did not write (notes.txt)" in one_error_line(capsys)
    res = tmp_path / "res"
    assert run("--out", str(res)) == 0
    assert cli.main(["plot", str(res), "--out", str(d)]) == 2
    assert "holds files ftctrl did not write (notes.txt)" in one_error_line(capsys)
    assert cli.main(["plot", str(res), "--out", str(res)]) == 2  # a run directory is not a figures directory
    assert "holds ftctrl run output" in one_error_line(capsys)
    assert tree(d) == {"notes.txt": USER_BYTES}


def test_sweep_outputs_have_the_same_modes_as_run_outputs(tmp_path):
    old = os.umask(0o022)
    try:
        sw = tmp_path / "s.yaml"
        sw.write_text("name: s\nbase: minimal\nset: {duration: 0.2, control_dt: 1.0e-3}\n"
                      "axes: [{list: [{initial.x: 1.0}, {initial.x: 2.0}]}]\n")
        assert cli.main(["sweep", str(sw), "--out", str(tmp_path / "sw")]) == 0
        assert run("--out", str(tmp_path / "run")) == 0
    finally:
        os.umask(old)
    files = [tmp_path / "sw" / "results.parquet", tmp_path / "sw" / "sweep.json", *(tmp_path / "sw" / "runs").glob("*.json"),
             tmp_path / "run" / "summary.json", tmp_path / "run" / "ideal" / "timeseries.parquet"]
    assert len(files) == 6
    assert {stat.S_IMODE(p.stat().st_mode) for p in files} == {0o644}


def test_claim_lists_at_most_three_foreign_names(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    for i in range(5):
        (d / f"f{i}").write_text("x")
    with pytest.raises(outputs.ConfigError, match=r"\(f0, f1, f2 and 2 more\)"):
        outputs.claim(d, "run")


def test_real_process_refusal_is_one_line(tmp_path):
    f = tmp_path / "f.txt"
    f.write_bytes(USER_BYTES)
    scn = tmp_path / "s.yaml"
    scn.write_text(textwrap.dedent("""\
        name: s
        duration: 0.2
        control_dt: 1.0e-3
        initial: {x: 1.0, y: 1.0, theta: 0.4}
        """))
    proc = subprocess.run([sys.executable, "-m", "ftctrl", "run", str(scn), "--out", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert f.read_bytes() == USER_BYTES
