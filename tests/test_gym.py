"""ftctrl.gym (issue 21, section 1): registration, the suite's episodes bit for bit, check_env, the
vector env, --policy on the board, rendering and rerun recording.

Small suites written here (an ideal task at control_dt 2e-3 and a MuJoCo task of 1 s), so that
every property is checked in seconds."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ftctrl.gym  # noqa: E402,F401  (registers ftctrl/Stabilize-v0)
from ftctrl import cli, runner  # noqa: E402
from ftctrl.bench import run as bench_run  # noqa: E402
from ftctrl.bench import suite as suite_mod  # noqa: E402
from ftctrl.gym import ControllerPolicy, StabilizeEnv, rollout  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / "examples" / "gym_policy.py"
KEYS = ("status", "failure", "failure_t", "settling_time", "final_window_error", "energy_body", "tv_body", "v_max",
        "success", "time", "bound", "effort", "chattering", "composite")

IDEAL = """\
name: gymsmall
version: "0.1"
dev_seeds: [1, 2, 3]
control_dt: 2.0e-3
tasks:
  - name: easy
    why: "a unicycle law settles here"
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, disturbance.preset: none}
    horizon: 15.0
    tolerance: 0.05
    v_max: 1.0
    start: {radius: [0.5, 1.0], heading: [-0.8, 0.8]}
  - name: disturbed
    why: "the paper's disturbances as body-speed errors, one drawn per episode"
    base: minimal
    plant: ideal
    set: {ideal.model: unicycle, ideal.disturbance_reading: body}
    horizon: 10.0
    tolerance: 0.05
    v_max: 1.0
    start: {radius: [0.5, 1.0], heading: [-0.8, 0.8]}
    random:
      disturbance.preset: {choice: [case1, case2, case3]}
"""

ROBOT = """\
name: gymrobot
version: "0.1"
dev_seeds: [1, 2]
control_dt: 1.0e-3
tasks:
  - name: robot_short
    why: "the warehouse AMR with odometry, noise and body-speed disturbances, 1 s"
    base: physics_case1_anftsmc
    plant: mujoco
    set: {mujoco.disturbance_mapping: body, mujoco.feedback: odometry, mujoco.noise.position_std: 0.005,
          mujoco.noise.heading_std: 0.005, mujoco.noise.seed: 3}
    horizon: 1.0
    tolerance: 0.02
    start: {radius: [0.3, 1.5], heading: [-3.14159, 3.14159]}
"""


@pytest.fixture
def ideal_suite(tmp_path) -> str:
    p = tmp_path / "gymsmall.yaml"
    p.write_text(IDEAL)
    return str(p)


@pytest.fixture
def robot_suite(tmp_path) -> str:
    p = tmp_path / "gymrobot.yaml"
    p.write_text(ROBOT)
    return str(p)


def _bench(suite: str, ctrl: str, tmp: Path, task: str):
    """The bench's episode records of ``task`` and each run's final state (from the sweep's run files)."""
    s = suite_mod.load(suite)
    recs = bench_run.run_tasks(s, bench_run.controller_spec(ctrl), "dev", None, tmp, tasks=[task])
    finals = {}
    for p in (tmp / task / "out" / "runs").glob("*.json"):
        d = json.loads(p.read_text())
        finals[d["index"]] = d["rows"][0]["final"]
    return s, recs, finals


# --- registration -------------------------------------------------------------------------------


def test_make_after_import_and_with_the_module_prefix_in_a_fresh_interpreter(ideal_suite):
    env = gymnasium.make("ftctrl/Stabilize-v0", task="easy", suite=ideal_suite)
    assert isinstance(env.unwrapped, StabilizeEnv) and env.unwrapped.task.name == "easy"
    code = ("import sys, gymnasium; assert 'ftctrl.gym' not in sys.modules; "
            f"e = gymnasium.make('ftctrl.gym:ftctrl/Stabilize-v0', task='easy', suite={ideal_suite!r}); "
            "o, _ = e.reset(seed=1); print(type(e.unwrapped).__name__, o.dtype, e.spec.vector_entry_point)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["StabilizeEnv", "float64", "ftctrl.gym.vector:StabilizeVectorEnv"]


def test_an_unknown_task_is_a_config_error_naming_the_tasks(ideal_suite):
    from ftctrl.config import ConfigError

    with pytest.raises(ConfigError, match="easy, disturbed"):
        StabilizeEnv("nope", ideal_suite)


# --- the suite's episodes ---------------------------------------------------------------------


def test_a_seed_gives_the_same_episode_bit_for_bit(ideal_suite):
    env = StabilizeEnv("disturbed", ideal_suite)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(400, 2))

    def play(seed):
        obs, info = env.reset(seed=seed)
        seq = [obs]
        for a in actions:
            obs, r, te, tr, info = env.step(a)
            seq.append(np.append(obs, r))
        return np.concatenate(seq), info["t"]

    a, _ = play(7)
    b, _ = play(7)
    c, _ = play(8)
    assert a.tobytes() == b.tobytes()  # bit for bit
    assert a.tobytes() != c.tobytes()  # another seed, another episode


def test_a_built_in_controller_through_the_env_equals_the_bench_episode_exactly(ideal_suite, tmp_path):
    # aicardi1995 (unicycle) as a policy: its episode record (metrics and scores) and final
    # state equal what ftctrl bench ran for the same task and dev seed, with ==, on both tasks
    for task in ("easy", "disturbed"):
        s, recs, finals = _bench(ideal_suite, "aicardi1995", tmp_path / task, task)
        env = gymnasium.make("ftctrl/Stabilize-v0", task=task, suite=ideal_suite)
        pol = ControllerPolicy(env, "aicardi1995")
        for i, seed in enumerate(s.spec.dev_seeds):
            rec, _ = rollout(env, pol, seed=seed)
            assert {k: rec[k] for k in KEYS} == {k: recs[i][k] for k in KEYS}, (task, seed)
            assert all(rec["final"][k] == finals[i][k] for k in ("x", "y", "theta")), (task, seed)
        assert task != "easy" or all(r["success"] for r in recs)  # it settles: the scores compared are not all 0


def test_the_mujoco_env_equals_the_bench_episode_bit_for_bit_where_the_bench_runs_it_alone(tmp_path):
    # a robot task (odometry, noise, body-speed disturbances) with one dev seed: ftctrl bench runs
    # a group of one on the single plant (sweep.runs.run_task), as the env does: its record
    # (metrics, scores) and final state equal the bench's with ==
    p = tmp_path / "gymrobot1.yaml"
    p.write_text(ROBOT.replace("dev_seeds: [1, 2]", "dev_seeds: [2]"))
    s, recs, finals = _bench(str(p), "aicardi1995/robot", tmp_path / "b", "robot_short")
    env = StabilizeEnv("robot_short", str(p))
    pol = ControllerPolicy(env, "aicardi1995/robot")
    rec, _ = rollout(env, pol, seed=2)
    assert {k: rec[k] for k in KEYS} == {k: recs[0][k] for k in KEYS}
    assert all(rec["final"][k] == finals[0][k] for k in ("x", "y", "theta"))
    assert rec["status"] == "ok" and rec["energy_body"] > 0.0  # a run that moved: the compared numbers are not 0


def test_the_mujoco_env_equals_the_single_run_and_the_batched_bench_exactly(tmp_path, monkeypatch):
    # MuJoCo: the env drives the single plant (MujocoPlant), so it equals `ftctrl run` of the
    # episode's scenario bit for bit. ftctrl bench runs a group of two or more MuJoCo episodes on
    # the batched plant: its physics is the single plant's bit for bit, the batched law computes
    # the scalar law's bits (mathops: Ops.power, sqrt) and the streamed metrics sum as the single
    # run does (per member, in chunks of 100 rows), so the env's record and final state are the
    # bench's with == (benchmarks/batch_exactness.py, benchmarks/results/batch_exactness.json).
    # One CPU seen: the bench steps its three episodes as one batch (it splits a batch over the CPUs)
    from ftctrl.plants.mujoco import entry

    monkeypatch.setattr(entry.os, "cpu_count", lambda: 1)
    robot_suite = tmp_path / "gymrobot3.yaml"
    robot_suite.write_text(ROBOT.replace("dev_seeds: [1, 2]", "dev_seeds: [1, 2, 3]"))
    robot_suite = str(robot_suite)
    s, recs, finals = _bench(robot_suite, "aicardi1995/robot", tmp_path / "b", "robot_short")
    env = StabilizeEnv("robot_short", robot_suite)
    pol = ControllerPolicy(env, "aicardi1995/robot")
    for i, seed in enumerate(s.spec.dev_seeds):
        rec, _ = rollout(env, pol, seed=seed)
        e = env
        scn = bench_run.episode_scenario(e.episodes.suite, e.task, e.episodes.base,
                                         {**e.episodes.common, "controller": pol.spec, **e.ep.overrides()})
        single = runner.run(scn)[0]
        assert rec["metrics"] == single.metrics
        assert all(rec["final"][k] == single.trajectory.final[k] for k in ("t", "x", "y", "theta", "x_fb", "y_fb", "theta_fb"))
        assert all(rec["final"][k] == finals[i][k] for k in ("x", "y", "theta"))
        assert {k: rec[k] for k in (*KEYS, "composite")} == {k: recs[i][k] for k in (*KEYS, "composite")}
        assert rec["energy_body"] > 0.0  # a run that moved: the compared numbers are not 0


def test_the_vector_env_with_a_controller_equals_the_batched_bench_exactly(robot_suite, tmp_path):
    # the vector env steps the batched plant ftctrl bench runs MuJoCo tasks on: a built-in
    # controller driven through it (its batched law) ends every episode in the bench's final
    # state, with ==, whatever the grouping (the bench splits its episodes over the CPUs)
    s, recs, finals = _bench(robot_suite, "aicardi1995/robot", tmp_path, "robot_short")
    n = len(s.spec.dev_seeds)
    envs = gymnasium.make_vec("ftctrl/Stabilize-v0", num_envs=n, vectorization_mode="vector_entry_point",
                              task="robot_short", suite=robot_suite)
    obs, _ = envs.reset(seed=list(s.spec.dev_seeds))
    pol = ControllerPolicy(envs, "aicardi1995/robot")
    pol.reset()
    steps = 0
    while True:
        obs, r, te, tr, info = envs.step(pol(obs))
        steps += 1
        if (te | tr).all():
            break
    assert steps == envs.n_steps and tr.all()
    for i in range(n):
        assert envs.plant.true_final(i) == {k: finals[i][k] for k in ("x", "y", "theta")}
        assert recs[i]["status"] == "ok"


# --- Gymnasium's checker ------------------------------------------------------------------------


CHECK = """
import sys, warnings, gymnasium, ftctrl.gym
from gymnasium.utils.env_checker import check_env
try:
    import mujoco
    mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
except Exception:
    ftctrl.gym.StabilizeEnv.metadata = {"render_modes": [], "render_fps": 30}  # no GL here: the render check is skipped
for which, task, suite in zip(sys.argv[1::3], sys.argv[2::3], sys.argv[3::3]):
    env = gymnasium.make("ftctrl/Stabilize-v0", task=task, suite=suite).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    print(which, "CHECKED", ftctrl.gym.StabilizeEnv.metadata["render_modes"])
    for w in caught:
        print(which, "WARNING", str(w.message).replace(chr(10), " "))
"""


def test_check_env_passes(ideal_suite, robot_suite):
    # in a fresh interpreter with MUJOCO_GL=egl, so that check_env's render check can make a frame;
    # one interpreter checks both envs, the ideal plant's and the robot's
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    args = ["ideal", "disturbed", str(ideal_suite), "robot", "robot_short", str(robot_suite)]
    out = subprocess.run([sys.executable, "-c", CHECK, *args], capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    for which in ("ideal", "robot"):
        lines = [x.split(" ", 1)[1] for x in out.stdout.splitlines() if x.startswith(which + " ")]
        assert any(x.startswith("CHECKED") for x in lines), which
        # the only warning allowed: Gymnasium's advice of a [-1, 1] action box (ours is in m/s, rad/s)
        warned = [x for x in lines if x.startswith("WARNING")]
        assert all("symmetric and normalized" in x for x in warned), (which, warned)


def test_reward_and_info_are_the_documented_terms(ideal_suite):
    from ftctrl.bench.scores import tolerance

    env = StabilizeEnv("easy", ideal_suite)
    env.reset(seed=1)
    _, r, te, tr, info = env.step(np.array([0.1, 0.2]))
    p = info["pose"]
    e = max(abs(p["x"]), abs(p["y"]), abs(p["theta"]))
    assert info["error"] == e and r == tolerance(e, 0.0, 0.05, 1.0) and 0 < r < 1
    assert info["effort"] == pytest.approx((0.1**2 + 0.2**2) * 2e-3)
    assert not te and not tr


def test_a_failure_terminates_and_is_scored_as_the_bench_scores_a_failure(ideal_suite):
    env = StabilizeEnv("easy", ideal_suite)
    env.reset(seed=1)
    _, r, te, tr, info = env.step(np.array([np.nan, 0.0]))
    assert te and not tr and r == 0.0 and "failure" in info
    assert info["bench"]["status"] == "failed" and info["bench"]["composite"] == 0.0


def test_success_hold_terminates_early_and_pays_the_rest_of_the_horizon(ideal_suite):
    env = StabilizeEnv("easy", ideal_suite, success_hold=0.5)
    pol = ControllerPolicy(env, "aicardi1995")
    env.reset(seed=1)
    pol.reset()
    obs, total, n = env.reset(seed=1)[0], 0.0, 0
    pol.reset()
    while True:
        obs, r, te, tr, info = env.step(pol(obs))
        total, n = total + r, n + 1
        if te or tr:
            break
    assert te and info["is_success"] and n < env.n_steps and "bench" not in info
    assert r > env.n_steps - n  # the terminal step paid the remaining steps at 1


# --- the vector env ---------------------------------------------------------------------------


def test_the_vector_env_on_the_batched_plant(robot_suite):
    envs = gymnasium.make_vec("ftctrl/Stabilize-v0", num_envs=3, vectorization_mode="vector_entry_point",
                              task="robot_short", suite=robot_suite)
    from ftctrl.gym.vector import StabilizeVectorEnv

    assert isinstance(envs, StabilizeVectorEnv)
    obs, info = envs.reset(seed=[1, 2, 5])
    single = StabilizeEnv("robot_short", robot_suite)
    acts = np.array([[0.3, 0.5], [-0.2, 1.0], [0.1, -0.4]])
    o1 = [single.reset(seed=s)[0] for s in (1, 2, 5)]
    assert np.array_equal(obs, np.array(o1))  # the same episodes' first observations
    for _ in range(200):
        obs, r, te, tr, info = envs.step(acts)
    for i, s in enumerate((1, 2, 5)):  # each member against the single env stepped alone (batched maths: bounded)
        single.reset(seed=s)
        for _ in range(200):
            o, rr, *_ = single.step(acts[i])
        assert obs[i] == pytest.approx(o, rel=1e-7, abs=1e-9)
        assert r[i] == pytest.approx(rr, rel=1e-6, abs=1e-9)
    with pytest.raises(ValueError, match="all its members together"):
        envs.reset(options={"reset_mask": np.array([True, False, True])})


# --- a policy on the board ----------------------------------------------------------------------


def test_bench_run_policy_puts_a_policy_file_on_the_board(ideal_suite, tmp_path, capsys):
    out = tmp_path / "p"
    spec = f"{POLICY}:policy"
    assert cli.main(["bench", "run", "--suite", ideal_suite, "--policy", spec, "--out", str(out), "-q"]) == 0
    doc = json.loads((out / "bench.json").read_text())
    assert doc["policy"]["sha256"] == hashlib.sha256(POLICY.read_bytes()).hexdigest()
    assert doc["provenance"]["policy"]["spec"] == spec and doc["controller"]["name"] == "policy-gym_policy"
    # each episode's score is the one the env gives that policy for the same dev seed
    from ftctrl.gym import load_policy

    pol, _ = load_policy(spec)
    env = StabilizeEnv("easy", ideal_suite)
    for e in (e for e in doc["episodes"] if e["task"] == "easy"):
        rec, _ = rollout(env, pol, seed=suite_mod.load(ideal_suite).spec.dev_seeds[e["index"]])
        assert rec["composite"] == e["composite"] and rec["energy_body"] == e["energy_body"]
    assert doc["tasks"]["easy"]["successes"] == 3
    assert cli.main(["bench", "verify", str(out)]) == 0


def test_verify_refuses_a_policy_file_that_changed(ideal_suite, tmp_path, capsys):
    f = tmp_path / "mine.py"
    f.write_text("def policy(obs):\n    return (0.0, 0.0)\n")
    out = tmp_path / "p"
    assert cli.main(["bench", "run", "--suite", ideal_suite, "--policy", f"{f}:policy", "--out", str(out), "-q"]) == 0
    f.write_text("def policy(obs):\n    return (0.1, 0.0)\n")
    assert cli.main(["bench", "verify", str(out)]) == 2
    assert "has changed since the result was run" in capsys.readouterr().err


def test_bench_run_needs_a_controller_or_a_policy_not_both(ideal_suite, tmp_path, capsys):
    for argv in ([], ["aicardi1995", "--policy", f"{POLICY}:policy"]):
        assert cli.main(["bench", "run", *argv, "--suite", ideal_suite, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert "give a controller or --policy" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("spec,msg", [("nocolon", "MODULE:CALLABLE"), ("missing.py:policy", "no such file"),
                                      ("json:nothing", "has no 'nothing'"), ("json:__doc__", "not callable")])
def test_a_bad_policy_spec_is_one_line_exit_2(spec, msg, ideal_suite, tmp_path, capsys):
    assert cli.main(["bench", "run", "--suite", ideal_suite, "--policy", spec, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


# --- rendering and recording --------------------------------------------------------------------


RENDER = """
import numpy as np, gymnasium, ftctrl.gym, sys
try:
    import mujoco
    mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
except Exception as err:
    print("NOGL", err); sys.exit(0)
for which, task, suite in zip(sys.argv[1::3], sys.argv[2::3], sys.argv[3::3]):
    env = gymnasium.make("ftctrl/Stabilize-v0", task=task, suite=suite, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=1)
    a = env.render()
    for _ in range(300):
        env.step(np.array([0.4, 1.5]))
    b = env.render()
    print(which, a.shape, a.dtype, float(a.std()), float(np.abs(a.astype(int) - b).mean()))
"""


def test_rgb_array_frames_through_the_mujoco_renderer(ideal_suite, robot_suite):
    # one fresh interpreter renders both envs, the ideal plant's and the robot's
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    args = ["ideal", "easy", str(ideal_suite), "robot", "robot_short", str(robot_suite)]
    out = subprocess.run([sys.executable, "-c", RENDER, *args], capture_output=True, text=True, timeout=180, env=env)
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("NOGL"):
        pytest.skip(f"no GL backend here: {out.stdout.strip()}")
    lines = {x.split(" ", 1)[0]: x.split()[1:] for x in out.stdout.splitlines()}
    for which in ("ideal", "robot"):
        parts = lines[which]
        assert " ".join(parts[:3]) == "(120, 160, 3)" and parts[3] == "uint8", which
        assert float(parts[4]) > 1.0, which  # not a blank frame
        assert float(parts[5]) > 0.0, which  # the robot moved between the two frames


def test_rerun_record_saves_each_episode_and_never_replaces_a_file(ideal_suite, tmp_path):
    pytest.importorskip("rerun")
    from ftctrl.gym.record import RerunRecord

    env = RerunRecord(StabilizeEnv("easy", ideal_suite), str(tmp_path / "{task}-seed{seed}.rrd"))
    pol = ControllerPolicy(env, "aicardi1995")
    rollout(env, pol, seed=1)
    (path,) = env.paths
    assert path == tmp_path / "easy-seed1.rrd" and path.stat().st_size > 10_000
    import rerun as rr

    entities = {ch.entity_path for ch in rr.chunk.RrdReader(str(path)).stream()} if hasattr(rr, "chunk") else set()
    if entities:
        assert any(e.startswith("/world/ideal") or e.startswith("world/ideal") for e in entities)
    before = path.read_bytes()
    with pytest.raises(FileExistsError):
        rollout(env, pol, seed=1)
    assert path.read_bytes() == before


def vector_table(doc: dict) -> str:
    """docs/gym.md's throughput table, from benchmarks/results/gym_vector.json."""
    lines = ["| N | direct [env steps/s] | vector env [env steps/s] | ratio |", "|---|---|---|---|"]
    lines += [f"| {r['num_envs']} | {r['direct_steps_per_s']:,.0f} | {r['vector_steps_per_s']:,.0f} | {r['ratio']:.2f} |"
              for r in doc["rows"]]
    return "\n".join(lines)


def test_the_committed_vector_throughput_matches_its_results_file():
    doc = json.loads((ROOT / "benchmarks" / "results" / "gym_vector.json").read_text())
    text = (ROOT / "docs" / "gym.md").read_text()
    assert vector_table(doc) in text
    assert f"lowest ratio {doc['min_ratio']:.2f}" in text


@pytest.mark.parametrize("task", [t.name for t in suite_mod.load("default").tasks])
def test_every_task_of_the_default_suite_makes_a_finite_deterministic_episode(task):
    env = gymnasium.make("ftctrl/Stabilize-v0", task=task)
    seqs = []
    for _ in range(2):
        obs, first = env.reset(seed=11)
        seq = [obs]
        for _ in range(30):
            obs, r, te, tr, info = env.step(np.array([0.05, 0.2]))
            assert np.all(np.isfinite(obs)) and 0.0 <= r <= 1.0 and not tr
            seq.append(obs)
        seqs.append(np.concatenate(seq).tobytes())
    assert seqs[0] == seqs[1]
    assert first["seed"] == 11 and first["episode_index"] == 0  # seed 11: the suite's dev episode 0


def test_the_committed_ppo_numbers_match_their_results_file():
    import statistics

    doc = json.loads((ROOT / "benchmarks" / "results" / "gym_ppo.json").read_text())
    text = " ".join((ROOT / "docs" / "gym.md").read_text().split())
    med = statistics.median(e["final_window_error"] for e in doc["episodes_detail"])
    assert f"{doc['timesteps']} decisions ({doc['control_steps']} control steps" in text
    assert f"{doc['train_s']:.0f} s of training" in text
    assert f"{doc['successes']} of {doc['episodes']} episodes settled, with mean composite {doc['composite_mean']:.3f}" in text
    assert f"median final-window error of {med:.2f} m" in text


def test_docs_quote_the_batch_exactness_table_as_recorded():
    """docs/gym.md's table of where single and batched runs differ, from benchmarks/results/batch_exactness.json."""
    import benchmark_script

    mod = benchmark_script.load("batch_exactness")
    doc = json.loads(mod.OUT.read_text())
    assert not doc["quick"] and doc["rows"]
    assert mod.table(doc) in (ROOT / "docs" / "gym.md").read_text()
