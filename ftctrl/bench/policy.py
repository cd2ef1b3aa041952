"""A policy on the scored suite (``ftctrl bench run --policy MODULE:CALLABLE``): any callable from
observation to action, run episode by episode through :mod:`ftctrl.gym`'s env (the bench's
scenarios and scores), scored and written like a controller's result. Kept apart from
:mod:`.run` so that the bench's runner does not import the env that imports it."""

from __future__ import annotations

import json
from pathlib import Path

from .. import outputs
from ..config import ConfigError
from . import scores as scores_mod
from . import seeds as seeds_mod
from .run import BENCH_FILES, FORMAT, _commit, _write_parquet, plugin_records, summarize
from .suite import Suite, manifest


def policy_tasks(suite: Suite, policy, split: str, salt: bytes | None, tasks: list[str] | None = None) -> list[dict]:
    """The episode records of a policy (an observation -> action callable, :mod:`ftctrl.gym`) on
    the suite's tasks, run one by one through ``ftctrl.gym``'s env (the same scenarios and
    scores as :func:`run_tasks`; the env equals a bench episode: tests/test_gym.py)."""
    from ..gym.env import StabilizeEnv
    from ..gym.policy import rollout

    records = []
    for task in suite.tasks:
        if tasks is not None and task.name not in tasks:
            continue
        env = StabilizeEnv(task.name, suite)
        for ep in seeds_mod.episodes(suite, task, split, salt):
            rec, _ = rollout(env, policy, options={"episode": ep})
            rec = {"task": task.name, "tier": task.tier, "split": split, "index": ep.index,
                   **{k: rec[k] for k in ("status", "failure", "failure_t", "settling_time", "final_window_error",
                                          "energy_body", "tv_body", "v_max", *scores_mod.SCORES, "t_ref")}}
            if split == "dev":
                rec.update({"r": ep.r, "x0": ep.x, "y0": ep.y, "theta0": ep.theta, "drawn": ep.drawn})
            records.append(rec)
        env.close()
    return records


def run_policy(suite: Suite, spec: str, split: str = "dev", salt: bytes | None = None, out: str | Path | None = None,
               overwrite: bool = False) -> dict:
    """``ftctrl bench run --policy MODULE:CALLABLE``: score a policy, write ``bench.json`` and
    ``episodes.parquet`` (the policy's spec, file and SHA-256 in the provenance)."""
    from ..gym.policy import load_policy
    from ..results import _clean, versions

    policy, prec = load_policy(spec)
    if split == "test" and salt is None:
        raise ConfigError("--split test", "!needs the held-out salt: pass --salt-file FILE", source="command line")
    ctrl = {"name": "policy-" + Path(prec["file"] or prec["module"]).stem, "preset": prec["callable"]}
    out = Path(out or Path("results") / f"bench-{ctrl['name']}-{ctrl['preset']}-{split}")
    od = outputs.claim(out, "bench", overwrite, names=BENCH_FILES)
    with od:
        records = policy_tasks(suite, policy, split, salt)
        doc = {"ftctrl_bench": FORMAT, "controller": ctrl, "policy": prec, "split": split,
               "provenance": {"manifest": manifest(suite), "suite_source": str(Path(suite.source).resolve()),
                              "versions": versions(), "commit": _commit(), "plugins": plugin_records(),
                              "policy": prec, "seed_commitment": suite.spec.commitment if split == "test" else None,
                              "dev_seeds": list(suite.spec.dev_seeds) if split == "dev" else None},
               "weights": vars(suite.spec.weights), **summarize(suite, records), "episodes": records}
        doc = _clean(doc)
        stage = od.stage()
        _write_parquet(stage / "episodes.parquet", records)
        (stage / "bench.json").write_text(json.dumps(doc, indent=1) + "\n")
        od.commit(stage, last="bench.json")
    return doc


def rerun(suite: Suite, rec: dict, tasks: list[str]) -> list[dict]:
    from ..gym.policy import load_policy

    policy, now = load_policy(rec["spec"])
    if now["sha256"] != rec["sha256"]:
        raise ConfigError(f"--policy {rec['spec']}", f"!has changed since the result was run (SHA-256 "
                          f"{str(now['sha256'])[:12]}..., recorded {str(rec['sha256'])[:12]}...)", source="bench.json")
    return policy_tasks(suite, policy, "dev", None, tasks)
