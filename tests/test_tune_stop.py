"""Ctrl-C in ``ftctrl tune`` (ftctrl/tune_stop.py): the batch in flight stops at its next step, the
study stays resumable, and one line says so (exit 130). No wall-clock asserts: step counts, exit
codes, messages and the storage's trials."""

import _thread
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from tune_suite import SUITE

from ftctrl import runner, scenario
from ftctrl.loop import BatchStopped

ROOT = Path(__file__).resolve().parents[1]


def test_an_interrupt_stops_every_group_of_a_threaded_batch_at_its_next_step():
    # two groups of a MuJoCo batch, each stepped in its own thread (20 s episodes); the first
    # group interrupts the main thread at its step 20 (as Ctrl-C would): the interrupt is raised
    # from run_batch_metrics, and neither group ran its episode out (before, the main thread
    # waited for both whole episodes)
    scn = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml",
                        ["plant=mujoco", "duration=20.0", "controller.name=aicardi1995", "controller.preset=robot"])
    ics = [(1.0, 0.5, 0.3), (-0.8, 0.4, -1.0)]
    groups = runner.make_batch(scn, "mujoco", ics, nthread=2)
    assert [g.batch for g in groups] == [1, 1]
    steps = [0, 0]

    def counting(i, step):
        def wrapped(k, u0, u1, alive):
            steps[i] = k + 1
            if i == 0 and k == 20:
                _thread.interrupt_main()
            return step(k, u0, u1, alive)
        return wrapped

    for i, g in enumerate(groups):
        g.step = counting(i, g.step)
    with pytest.raises(KeyboardInterrupt):
        runner.run_batch_metrics(scn, "mujoco", ics, groups=groups)
    assert scn.n_steps == 20000
    # (the second group may not have reached its first step when the stop came: a busy machine)
    assert 20 < steps[0] < scn.n_steps and 0 <= steps[1] < scn.n_steps, steps


def test_a_stop_event_ends_a_batch_loop_with_batch_stopped():
    import threading

    from ftctrl import metrics
    from ftctrl.loop import log_names, simulate_batch_metrics

    scn = scenario.load(ROOT / "scenarios" / "physics_case1_anftsmc.yaml", ["plant=mujoco", "duration=1.0"])
    (plant,) = runner.make_batch(scn, "mujoco", [(1.0, 0.5, 0.3)], nthread=1)
    ctrl = scn.controller.build()
    acc = metrics.BatchMetrics(1, (*log_names(ctrl), *plant.metric_columns, *plant.step_columns), scn.control_dt,
                               scn.n_steps, controller=ctrl)
    stop = threading.Event()
    stop.set()
    with pytest.raises(BatchStopped, match="step 0 of 1000"):
        simulate_batch_metrics(ctrl, plant, scn.n_steps, acc, stop=stop)




def test_ctrl_c_in_ftctrl_tune_prints_one_line_exits_130_and_the_study_resumes(tmp_path):
    pytest.importorskip("optuna")
    from ftctrl import cli
    from ftctrl import tune as tune_mod

    suite = tmp_path / "tinystop.yaml"
    suite.write_text(SUITE)
    out = tmp_path / "study"
    argv = ["tune", "posq", "--suite", str(suite), "--tasks", "near", "--gains", "K_v,K_alpha", "--out", str(out)]
    # 500 trials: far more than run before the interrupt, which is sent once trial 1 has completed
    p = subprocess.Popen([sys.executable, "-m", "ftctrl", *argv, "--trials", "500"], stderr=subprocess.PIPE, text=True,
                         cwd=tmp_path)
    lines = []
    for line in p.stderr:
        lines.append(line.rstrip("\n"))
        if line.startswith("trial 1: complete"):
            p.send_signal(signal.SIGINT)
            break
    rest = p.stderr.read().splitlines()
    assert p.wait() == 130, lines + rest
    assert len(rest) == 1 and rest[0].startswith("interrupted: "), rest  # one line, no traceback
    study = tune_mod.storage(out / tune_mod.DB)
    import optuna
    from optuna.trial import TrialState

    st = optuna.load_study(study_name=tune_mod.STUDY_NAME, storage=study)
    done = st.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
    assert 2 <= len(done) < 500
    assert f"keeps {len(st.get_trials(states=(TrialState.COMPLETE,)))} complete" in rest[0]
    assert not st.get_trials(states=(TrialState.RUNNING,))  # the trial in flight is closed (failed), not left running
    assert len(st.get_trials(states=(TrialState.FAIL,))) <= 1
    assert (out / "tune.json").is_file() and (out / "best.yaml").is_file()  # written from the complete trials
    # the same command resumes the study: one trial more
    assert cli.main([*argv, "--trials", "1", "-q"]) == 0
    st = optuna.load_study(study_name=tune_mod.STUDY_NAME, storage=tune_mod.storage(out / tune_mod.DB))
    assert len(st.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))) == len(done) + 1


def test_an_interrupt_outside_the_simulations_is_noted_and_raised_where_it_is_safe():
    # outside a trial's simulations (Optuna's sampler, its SQLite writes) the first interrupt is
    # only noted: the study stops after the trial in flight, or the next trial's simulations
    # raise it before they start; a second one raises at once; inside the simulations at once
    from ftctrl.tune_stop import StopRequest

    class Study:
        stopped = False

        def stop(self):
            self.stopped = True

    s = StopRequest()
    with s.simulations():
        with pytest.raises(KeyboardInterrupt):
            s.handler(signal.SIGINT, None)
    s = StopRequest()
    s.handler(signal.SIGINT, None)  # noted, not raised
    study = Study()
    s.callback(study, None)
    assert s.requested and study.stopped
    with pytest.raises(KeyboardInterrupt):
        with s.simulations():
            pass
    with pytest.raises(KeyboardInterrupt):
        s.handler(signal.SIGINT, None)  # the second Ctrl-C
    quiet = StopRequest()
    quiet.callback(study := Study(), None)
    assert not study.stopped
