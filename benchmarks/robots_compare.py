"""Both bundled robots side by side in the compare benchmark and the robust baseline's Monte Carlo
(issue 20, section 3; the ladder of the same cases is ``benchmarks/robots.py``).

- ``compare``: the sweep of ``benchmarks/sweeps/compare.yaml`` (ANFTSMC, NFTSMC and Defoort with the
  paper presets on cases (42)-(44), three starts) on each robot's MuJoCo plant, D0 and D1 through
  ``servo_inverse`` as in the bundled cases. warehouse_amr: ``physics_case{1,2,3}_anftsmc`` from
  compare.yaml's starts (1, 1, 0.46), (10, 10, 0.46), (0.5, -0.5, -0.3), 12 s. turtlebot3_burger:
  ``tb3_case{1,2,3}_anftsmc`` (D0 x 0.123, D1 x 0.339) from (0.5, 0.5, 0.46), (1.23, 1.23, 0.46),
  (0.25, -0.25, -0.3), 20 s: the near starts halved as the bundled TB3 cases halve (1, 1), the far
  one scaled by the ratio of the top speeds (10 x 0.123; halved it would be 7.1 m, 36 s at top
  speed, beyond the horizon).
- ``robust_mc``: ``aicardi1995_robust/robust`` (scaled to each robot's envelope) on the draws of
  ``benchmarks/sweeps/robustness_aicardi.yaml`` (D0, D1 as body-speed errors, friction, payload,
  feedback noise; 20 s; settled = within 0.01 m and 0.01 rad to the end), the first ``--n`` of
  seed 11 (default 40, not the 200 of ``benchmarks/baselines_robot.py``, so that both robots run in
  a few minutes). On the Burger the start (1, 0.5, 0) is halved to (0.5, 0.25, 0), the D0 and D1
  amplitude ranges are scaled by 0.123 and 0.339, and the payload range 0-30 kg (up to 96 % of the
  31.3 kg AMR) by the mass ratio to 0-0.96 kg; friction and noise ranges are unchanged.

Prints the tables, writes benchmarks/results/robots_compare.json (every run's outcome) and the
``robots_compare`` section of docs/benchmarks.md, with what holds on both robots and what is one
robot's. ``--render`` rewrites the section from the results file.

    .venv/bin/python benchmarks/robots_compare.py [--workers 2] [--n 40] [--render]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections import Counter
from datetime import datetime, timezone
from pathlib import Path

import pyarrow.parquet as pq
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import sweep  # noqa: E402
from ftctrl.bench.stats import wilson  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import fmt, markdown_table  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "robots_compare.json"
SCN = ROOT / "scenarios"
SWEEPS = ROOT / "benchmarks" / "sweeps"
ROBOTS = ("warehouse_amr", "turtlebot3_burger")
CONTROLLERS = ("anftsmc", "nftsmc", "defoort2016")
CASES = ("case1", "case2", "case3")
COMPARE = {
    "warehouse_amr": {"base": "physics_{case}_anftsmc.yaml", "duration": 12.0,
                      "starts": [(1.0, 1.0, 0.4636476), (10.0, 10.0, 0.4636476), (0.5, -0.5, -0.3)]},
    "turtlebot3_burger": {"base": "tb3_{case}_anftsmc.yaml", "duration": 20.0,
                          "starts": [(0.5, 0.5, 0.4636476), (1.23, 1.23, 0.4636476), (0.25, -0.25, -0.3)]},
}
D0_SCALE, D1_SCALE, MASS_RATIO = 0.123, 0.339, 1.0 / 31.3  # the Burger against the AMR (module docstring)
MC_CONTROLLER = {"name": "aicardi1995_robust", "preset": "robust"}


class _Quiet:
    def advance(self, n, failed):
        pass

    def finish(self):
        pass


def _run(spec: dict, tmp: Path, workers: int) -> tuple[list[dict], float]:
    p = tmp / f"{spec['name']}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    sw = sweep.load(p)
    t0 = time.perf_counter()
    sweep.execute(sw, tmp / spec["name"], workers=workers, progress=_Quiet())
    wall = time.perf_counter() - t0
    keep = ("status", "failure", "failure_t", "settling_time", "initial.x", "initial.y", "initial.theta", "controller.name",
            "peak_slip_lateral", "peak_torque")
    rows = pq.read_table(tmp / spec["name"] / "results.parquet").to_pylist()
    return [{k: r.get(k) for k in keep} for r in rows], wall


def compare_specs() -> list[tuple[str, str, dict]]:
    out = []
    for robot in ROBOTS:
        c = COMPARE[robot]
        for case in CASES:
            out.append((robot, case, {
                "name": f"compare_{robot}_{case}", "base": str(SCN / c["base"].format(case=case)),
                "set": {"plant": "mujoco", "duration": c["duration"]},
                "axes": [{"grid": {"controller.name": list(CONTROLLERS)}},
                         {"list": [{"initial.x": x, "initial.y": y, "initial.theta": th} for x, y, th in c["starts"]]}]}))
    return out


def mc_spec(robot: str, n: int) -> dict:
    d = yaml.safe_load((SWEEPS / "robustness_aicardi.yaml").read_text())
    d["name"] = f"robust_mc_{robot}"
    d["base"] = str(SWEEPS / d["base"])
    d["set"] = {**d["set"], "controller": dict(MC_CONTROLLER)}
    ax = d["axes"][0]["random"]
    ax["n"] = n
    if robot == "turtlebot3_burger":
        keys = ax["keys"]
        d["set"].update({"mujoco.model": "turtlebot3_burger", "initial.x": 0.5, "initial.y": 0.25, "initial.theta": 0.0})
        for k, s in (("disturbance.D0.0.amplitude", D0_SCALE), ("disturbance.D1.0.amplitude", D1_SCALE),
                     ("mujoco.payload_mass", MASS_RATIO)):
            keys[k] = {"uniform": [round(v * s, 6) for v in keys[k]["uniform"]]}
    return d


def _reason(r: dict) -> str:
    return r["failure"].split(" (")[0].split(":")[0] if r["failure"] else ""


def summary(runs: list[dict]) -> dict:
    settled = [r["settling_time"] for r in runs if r["status"] == "ok" and r["settling_time"] is not None]
    return {"runs": len(runs), "completed": sum(r["status"] == "ok" for r in runs), "settled": len(settled),
            "median_settling_s": sorted(settled)[len(settled) // 2] if settled else None,
            "failures": dict(sorted(Counter(_reason(r) for r in runs if r["failure"]).items()))}


def _median_failure_t(by_case: dict) -> float | None:
    ts = sorted(r["failure_t"] for case in CASES for r in by_case[case] if r["failure_t"] is not None)
    return ts[len(ts) // 2] if ts else None


def render(out: dict) -> str:
    """The docs section from the results record (also what the test regenerates)."""
    cmp_rows, same, differ = [], [], []
    for ctrl in CONTROLLERS:
        for case in CASES:
            cells = {rb: summary([r for r in out["compare"][rb][case] if r["controller.name"] == ctrl]) for rb in ROBOTS}
            cmp_rows.append([f"`{ctrl}/paper`", case] + [f"{cells[rb]['completed']} / {cells[rb]['settled']} of "
                                                        f"{cells[rb]['runs']}" for rb in ROBOTS]
                            + ["; ".join(f"{k} {v}" for k, v in cells[rb]["failures"].items()) or "none" for rb in ROBOTS])
            key = [(cells[rb]["completed"], cells[rb]["settled"]) for rb in ROBOTS]
            (same if key[0] == key[1] else differ).append(f"`{ctrl}/paper` {case}")
    tot = {rb: summary([r for case in CASES for r in out["compare"][rb][case]]) for rb in ROBOTS}
    mc = {rb: summary(out["robust_mc"][rb]) for rb in ROBOTS}
    ci = {rb: wilson(mc[rb]["settled"], mc[rb]["runs"]) for rb in ROBOTS}
    mc_rows = [[rb, mc[rb]["runs"], mc[rb]["completed"], mc[rb]["settled"], f"[{ci[rb][0]:.2f}, {ci[rb][1]:.2f}]",
                fmt(mc[rb]["median_settling_s"]), "; ".join(f"{k} {v}" for k, v in mc[rb]["failures"].items()) or "none"]
               for rb in ROBOTS]
    overlap = ci[ROBOTS[0]][0] <= ci[ROBOTS[1]][1] and ci[ROBOTS[1]][0] <= ci[ROBOTS[0]][1]
    a, b = ROBOTS
    settle_all = {rb: tot[rb]["settled"] for rb in ROBOTS}
    findings = [
        f"- **Holds on both robots:** the paper presets settle in {settle_all[a]} of {tot[a]['runs']} compare runs on {a} "
        f"and {settle_all[b]} of {tot[b]['runs']} on {b}; failure reasons: {a} "
        + "; ".join(f"{k} {v}" for k, v in tot[a]["failures"].items()) + f", {b} "
        + "; ".join(f"{k} {v}" for k, v in tot[b]["failures"].items()) + ". "
        + f"The (controller, case) cells agree in completed and settled counts in {len(same)} of {len(same) + len(differ)}"
        + (f"; they differ in {', '.join(differ)}." if differ else "."),
        "- **" + ("The same on both robots" if set(tot[a]["failures"]) == set(tot[b]["failures"]) else "One robot's")
        + ":** how the compare runs fail: " + "; ".join(
            f"{rb}: " + ", ".join(f"{k} in {v}" for k, v in tot[rb]["failures"].items())
            + f" (median failure time {fmt(_median_failure_t(out['compare'][rb]))} s)" for rb in ROBOTS) + ".",
        f"- **The robust baseline's Monte Carlo:** settled {mc[a]['settled']} of {mc[a]['runs']} on {a} "
        f"(Wilson 95 % [{ci[a][0]:.2f}, {ci[a][1]:.2f}]) and {mc[b]['settled']} of {mc[b]['runs']} on {b} "
        f"([{ci[b][0]:.2f}, {ci[b][1]:.2f}]): " + ("the intervals overlap, so the settled share is not shown to depend on "
                                                   "the robot at this many draws" if overlap else
                                                   "the intervals do not overlap: the settled share is one robot's"),
    ]
    md = ["## Both robots: the compare benchmark and the robust baseline's Monte Carlo", "",
          "<!-- Generated by benchmarks/robots_compare.py: do not edit by hand, rerun the script. -->", "",
          f"Command: `{out['command']}` ({out['timestamp']}, {out['wall_s']:.0f} s on the shared 2-core machine). "
          "Raw outcomes of every run: `benchmarks/results/robots_compare.json`; the scaling of the cases, starts and "
          "draws to the Burger is in the script's docstring (starts and disturbances scaled by the ratios of the top "
          "speeds and spin rates, payload by the mass ratio). The ladder of the same cases: 'Both robots side by side'.",
          "", "### The compare sweep on each robot's MuJoCo plant", "",
          "The paper presets of compare.yaml on cases (42)-(44), D0 and D1 through `servo_inverse`; each cell: runs "
          "that complete / runs that settle (max(|x|, |y|, |theta|) within 0.01 to the end), of the three starts.", "",
          markdown_table(["controller", "case", *[f"{rb}" for rb in ROBOTS], *[f"failures on {rb}" for rb in ROBOTS]],
                         cmp_rows), "",
          f"### `{MC_CONTROLLER['name']}/{MC_CONTROLLER['preset']}` in the robustness Monte Carlo", "",
          f"The first {out['n']} draws of robustness_aicardi.yaml (seed 11) on each robot, everything on (D0, D1 as "
          "body-speed errors, friction 0.3-1.0, payload, feedback noise 0-5 mm / 0-5 mrad, 20 s).", "",
          markdown_table(["robot", "runs", "completed", "settled", "settled share, Wilson 95 %", "median settling [s]",
                          "failures"], mc_rows), "", "What holds on both robots and what is one robot's:", "",
          *findings, ""]
    text = "\n".join(md)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--n", type=int, default=40, help="Monte Carlo draws per robot (default 40)")
    ap.add_argument("--render", action="store_true", help="only rewrite the docs section from the results file")
    args = ap.parse_args(argv)
    if args.render:
        write_section("robots_compare", render(json.loads(RESULTS.read_text())))
        return 0
    t_start = time.perf_counter()
    out = {"command": f"python benchmarks/robots_compare.py --workers {args.workers} --n {args.n}",
           "timestamp": datetime.now(timezone.utc).isoformat(timespec="seconds"), "versions": versions(), "n": args.n,
           "compare": {rb: {} for rb in ROBOTS}, "robust_mc": {}, "walls": {}}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for robot, case, spec in compare_specs():
            out["compare"][robot][case], out["walls"][spec["name"]] = _run(spec, tmp, args.workers)
            print(f"compare {robot} {case}: {summary(out['compare'][robot][case])}")
        for robot in ROBOTS:
            spec = mc_spec(robot, args.n)
            out["robust_mc"][robot], out["walls"][spec["name"]] = _run(spec, tmp, args.workers)
            print(f"robust_mc {robot}: {summary(out['robust_mc'][robot])}")
    out["wall_s"] = time.perf_counter() - t_start
    RESULTS.write_text(json.dumps(out, indent=1, default=float) + "\n")
    text = render(out)
    write_section("robots_compare", text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
