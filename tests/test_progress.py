"""Progress on stderr (a terminal only, at most 10 redraws a second, off with --quiet), and
MuJoCo's warnings turned into one ftctrl note per failed run, with no MUJOCO_LOG.TXT."""

import io
import os
import re
import subprocess
import sys
import threading

import numpy as np
import pyarrow.parquet as pq
import pytest

from ftctrl import cli, loop, progress, report, runner, scenario
from ftctrl.resources import bundled_scenarios

# explicit Euler with a very stiff servo at a long timestep: MuJoCo warns (QACC) while settling
UNSTABLE = ["--plant", "mujoco", "--set", "mujoco.integrator=euler", "--set", "mujoco.servo_kv=500", "--set",
            "mujoco.torque_limit=1e6", "--set", "mujoco.timestep=0.005", "--set", "control_dt=0.005",
            "--set", "duration=1.0"]
UNSTABLE_SWEEP = """\
name: unstable
base: physics_case1_anftsmc
set: {plant: mujoco, mujoco.integrator: euler, mujoco.servo_kv: 500, mujoco.torque_limit: 1.0e+6,
      mujoco.timestep: 0.005, control_dt: 0.005, duration: 1.0}
axes:
  - list: [{initial.x: 1.0}, {initial.x: 2.0}, {initial.x: 0.01, mujoco.servo_kv: 1.0}]
"""
SMALL_SWEEP = """\
name: small
base: paper_case1_anftsmc
set: {duration: 2.0, control_dt: 1.0e-3}
batch: 3
axes:
  - list: [{initial.x: 1.0}, {initial.x: 2.0}, {initial.x: 3.0}, {initial.x: 4.0}, {initial.x: 5.0}]
"""


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


class Clock:
    """A stand-in for ftctrl.progress's clock (time.monotonic)."""

    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def ftctrl(args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "ftctrl", *args], cwd=cwd, capture_output=True, text=True, **kw)


def under_pty(args, cwd) -> tuple[int, str, bytes]:
    """Run ftctrl with stderr on a pseudo-terminal (stdout a pipe): (exit code, stdout, stderr bytes)."""
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "ftctrl", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    err = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        err += chunk
    out = proc.stdout.read().decode()
    proc.wait(timeout=120)
    os.close(master)
    return proc.returncode, out, err


# --- MuJoCo warnings -----------------------------------------------------------------------------


def test_unstable_run_gives_one_note_no_mujoco_block_no_log_file(tmp_path):
    proc = ftctrl(["run", "physics_case1_anftsmc", *UNSTABLE, "--out", "o"], tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "WARNING" not in proc.stderr and "Nan, Inf" not in proc.stderr
    lines = [x for x in proc.stderr.strip().splitlines() if not x.startswith("warning:")]  # T1 beyond a short run
    assert len(lines) == 1, proc.stderr
    assert re.fullmatch(r"note: physics_case1_anftsmc \(mujoco\): MuJoCo reported an unstable simulation \(QACC\) "
                        r"at t=0\.005 s; counted as a failed run", lines[0]), lines[0]
    assert "FAILED [mujoco]" in proc.stdout and "mjWARN_BADQACC" in proc.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_unstable_sweep_gives_one_note_per_failed_run_and_batch_names_the_warning(tmp_path):
    (tmp_path / "sw.yaml").write_text(UNSTABLE_SWEEP)
    proc = ftctrl(["sweep", "sw.yaml", "--out", "o"], tmp_path)
    assert "WARNING" not in proc.stderr and "Nan, Inf" not in proc.stderr
    notes = sorted(line for line in proc.stderr.splitlines() if line.startswith("note:"))
    assert notes == [f"note: run {i} (mujoco): MuJoCo reported an unstable simulation (QACC) at t=0.005 s; "
                     "counted as a failed run" for i in (0, 1)], proc.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    rows = sorted(pq.read_table(tmp_path / "o" / "results.parquet").to_pylist(), key=lambda r: r["index"])
    # the batched physics run fails on the warning itself (as a single run does), not later on
    # whatever state MuJoCo's reset left behind
    assert [r["failure"] for r in rows[:2]] == ["MuJoCo warning mjWARN_BADQACC (unstable simulation)"] * 2
    assert rows[2]["status"] == "ok"


def test_mujoco_note_only_for_warnings():
    from ftctrl.plants.mujoco.entry import failure_note

    assert failure_note("run 3 (mujoco)", "MuJoCo warning mjWARN_CONTACTFULL (unstable simulation)", 1.5) == (
        "note: run 3 (mujoco): MuJoCo reported warning CONTACTFULL at t=1.5 s; counted as a failed run")
    assert failure_note("x", "robot flipped (chassis tilted more than 60 degrees)", 1.0) is None
    assert failure_note("x", None, None) is None


# --- the display through the command line ----------------------------------------------------------


def test_run_on_a_terminal_shows_progress_with_eta_and_results_stay_on_stdout(tmp_path):
    code, out, err = under_pty(["run", "paper_case1_anftsmc", "--out", "o"], tmp_path)
    assert code == 0, err
    text = err.decode()
    assert "\r" in text and "ftctrl run paper_case1_anftsmc:" in text and "ETA" in text and "ideal t=" in text
    assert text.endswith("\r\x1b[K")  # the status line is erased at the end
    assert "scenario paper_case1_anftsmc" in out and "wrote o/summary.json" in out
    assert "\r" not in out and "ETA" not in out


def test_quiet_on_a_terminal_writes_nothing_to_stderr(tmp_path):
    # 5 s of the 12 s case (past T1 = 4 s): the bar draws at its first update, so a shorter run shows the same property
    for args in (["run", "paper_case1_anftsmc", "--set", "duration=5", "--quiet", "--out", "o"],
                 ["--quiet", "run", "minimal", "--out", "o2"]):
        code, out, err = under_pty(args, tmp_path)
        assert code == 0 and err == b"", err
        assert "wrote" in out


def test_not_a_terminal_no_carriage_returns(tmp_path):
    proc = ftctrl(["run", "paper_case1_anftsmc", "--set", "duration=5", "--out", "o"], tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    (tmp_path / "s.yaml").write_text(SMALL_SWEEP)
    proc = ftctrl(["sweep", "s.yaml", "--out", "so"], tmp_path)
    assert proc.returncode == 0 and "\r" not in proc.stderr and "\x1b" not in proc.stderr
    assert "sweep small: 5 runs" in proc.stdout


def test_sweep_on_a_fake_terminal_and_quiet(tmp_path, monkeypatch):
    (tmp_path / "s.yaml").write_text(SMALL_SWEEP)
    err = FakeTTY()
    monkeypatch.setattr(sys, "stderr", err)
    assert cli.main(["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "a")]) == 0
    text = err.getvalue()
    assert text.startswith("\rftctrl sweep small:   0% runs 0/5, 0 failed | 0 s elapsed, ETA ?")
    assert text.endswith("\r\x1b[K") and "\n" not in text
    quiet = FakeTTY()
    monkeypatch.setattr(sys, "stderr", quiet)
    assert cli.main(["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert quiet.getvalue() == ""
    assert progress._active is None  # closed: nothing reports to it any more


def test_report_stages_every_run_against_its_total(monkeypatch):
    calls = []

    class Bar:
        total = report._work(True)

        def stage(self, text=None, done=None, resumed=False):
            calls.append((text, done))

    monkeypatch.setattr(report.runs, "_do_job", lambda job, keep=False: (job[0], {}, None))
    ics, results, _ = report._runs(True, Bar())
    n = len(results)
    assert n == len(report.CASES) * len(report.CONTROLLERS) * 2 * len(ics) + len(report.CASES)
    assert Bar.total == n * 12.0
    assert [t.split(":")[0] for t, _ in calls] == [f"run {i}/{n}" for i in range(1, n + 1)]
    assert [d for _, d in calls] == pytest.approx([i * 12.0 for i in range(n)])


# --- the display itself --------------------------------------------------------------------------------


def test_eta_and_redraws_at_most_ten_a_second(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(progress, "_clock", clock)
    term = FakeTTY()
    bar = progress.Progress("job", 1e6, stream=term)
    for _ in range(2048):  # 2,048 reports over 2 s
        clock.t += 1 / 1024
        bar.tick(1.0)
    assert 15 <= term.getvalue().count("\r") <= 21
    term = FakeTTY()
    bar = progress.Progress("job", 100.0, stream=term, part=100.0)
    clock.t += 2.0
    bar.tick(50.0)  # half done in 2 s
    assert term.getvalue() == "\rjob:  50% t=50.0/100 s | 2 s elapsed, ETA 2 s\x1b[K"


def test_log_stream_gets_a_plain_line_every_30_s_and_quiet_nothing(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(progress, "_clock", clock)
    log, quiet = io.StringIO(), FakeTTY()
    bars = [progress.Progress("job", 65.0, stream=log), progress.Progress("job", 65.0, stream=quiet, quiet=True)]
    for _ in range(520):
        clock.t += 0.125
        for b in bars:
            b.tick(0.125)
    for b in bars:
        b.close()
    assert log.getvalue().splitlines() == ["job:  46% | 30 s elapsed, ETA 35 s", "job:  92% | 1 min 00 s elapsed, ETA 5 s"]
    assert "\r" not in log.getvalue()
    assert quiet.getvalue() == ""


def test_ticks_from_many_threads_all_count():
    bar = progress.Progress("job", 1.0, stream=FakeTTY())

    def work():
        for _ in range(20000):
            bar.tick(1.0)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert bar._partial == 80000.0


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_worker_does_not_draw():
    with progress.Progress("job", 1.0, stream=FakeTTY()) as bar:
        assert progress.ticker() == bar.tick
        pid = os.fork()  # as ProcessPoolExecutor does for --workers (the heartbeat thread is running)
        if pid == 0:
            os._exit(0 if progress.ticker() is None and bar.mode == "off" and not bar._lock.locked() else 1)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0
        assert not bar._lock.locked() and progress.ticker() == bar.tick
    assert progress.ticker() is None


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_batched_loops_report_every_member_second(plant):
    name = "paper_case1_anftsmc" if plant == "ideal" else "physics_case1_anftsmc"
    scn = scenario.load(bundled_scenarios()[name], ["duration=1.0", "control_dt=1.0e-3", f"plant={plant}"])
    initials = [(1.0, 1.0, 0.2), (2.0, -1.0, 0.0), (0.5, 0.5, -0.3), (1.5, 0.0, 0.1)]
    with progress.Progress("job", 4.0, stream=FakeTTY()) as bar:
        if plant == "ideal":
            runner.run_ideal_batch_metrics(scn, initials)
        else:  # two groups in two Python threads
            runner.run_batch_metrics(scn, "mujoco", initials, nthread=2)
    assert bar._partial == pytest.approx(4 * 1.0)


def test_display_does_not_change_the_trajectory_or_the_observer_blocks(short_scenario, monkeypatch):
    scn = short_scenario
    monkeypatch.setattr(loop, "PROGRESS_STEPS", 50)  # reports every 50 steps, the observer every 200

    def run(active):
        sizes = []
        plant = runner.make_ideal_plant(scn)
        obs = lambda cols: sizes.append(len(cols["t"]))  # noqa: E731
        if not active:
            return loop.simulate(scn.controller.build(), plant, scn.n_steps, observer=obs, chunk=200), sizes
        with progress.Progress("job", scn.duration, stream=FakeTTY()) as bar:
            tr = loop.simulate(scn.controller.build(), plant, scn.n_steps, observer=obs, chunk=200)
        assert bar._partial == pytest.approx(scn.duration)
        return tr, sizes

    (a, sa), (b, sb) = run(False), run(True)
    assert sa == sb == [200, 200, 100]
    assert a.columns.keys() == b.columns.keys()
    for k in a.columns:
        np.testing.assert_array_equal(a.columns[k], b.columns[k])
    assert a.final == b.final
