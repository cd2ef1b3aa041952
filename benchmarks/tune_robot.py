"""The tuned ANFTSMC preset against the printed gains: dev and held-out test scores on the default suite.

Reads (or, when missing, runs) ``ftctrl bench run`` results under ``--keep DIR`` (the layout of
benchmarks/board.py: ``DIR/anftsmc-bench_tuned``, ``DIR/anftsmc-bench_tuned-test``, ...), prints a
table and writes benchmarks/results/tune_anftsmc_robot/scores.json (docs/tune.md quotes it;
tests/test_tune.py keeps the two in step). The test split needs the maintainers' salt
(``--salt-file``); only its scores are read. The study itself is ``ftctrl tune`` (docs/tune.md);
its record is benchmarks/results/tune_anftsmc_robot/tune.json. Run:
``.venv/bin/python benchmarks/tune_robot.py --keep DIR [--salt-file FILE]``. A dev result missing
under DIR is taken from the committed board (benchmarks/results/leaderboard.json) when that was
run on the same suite manifest.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ftctrl.bench import board, run, seeds, stats, suite  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "tune_anftsmc_robot" / "scores.json"
BOARD = ROOT / "benchmarks" / "results" / "leaderboard.json"
ENTRIES = (("anftsmc/bench_tuned", "dev"), ("anftsmc/bench_tuned", "test"), ("anftsmc/physics", "dev"),
           ("anftsmc/physics", "test"), ("anftsmc/paper", "dev"))


def table(rec: dict) -> str:
    """The Markdown table docs/tune.md shows (tests/test_tune.py checks it is there, as written here)."""
    from ftctrl.tables import markdown_table

    rows = list(rec["results"].values())
    tasks = list(rows[0]["tasks"]) if rows else []
    head = ["entry", "split", "mean composite [95 % CI]", "success", *[f"`{t}`" for t in tasks]]
    body = [[f"`{r['entry']}`", r["split"], f"{r['mean']:.3f} [{r['mean_ci'][0]:.3f}, {r['mean_ci'][1]:.3f}]",
             f"{r['success_mean']:.2f}", *[f"{r['tasks'][t]['successes']}/{r['tasks'][t]['episodes']}" for t in tasks]]
            for r in rows]
    return markdown_table(head, body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", required=True, help="bench results directory (reused when present)")
    ap.add_argument("--salt-file", help="the held-out salt, to run a missing test result")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    s = suite.load("default")
    sha = suite.manifest(s)["sha256"]
    rows = {}
    board_rec = json.loads(BOARD.read_text())
    on_board = {e["entry"]: e for e in board_rec["entries"]} if board_rec["manifest_sha256"] == sha else {}
    for entry, split in ENTRIES:
        out = Path(args.keep) / (entry.replace("/", "-") + ("-test" if split == "test" else ""))
        if not (out / "bench.json").is_file() and split == "dev" and entry in on_board:
            e = on_board[entry]  # a dev result of the committed board (same suite manifest)
            a = e["aggregate"]
            rows[f"{entry} {split}"] = {
                "entry": entry, "split": split, "mean": a["mean"], "mean_ci": a["mean_ci"], "iqm": a["iqm"],
                "success_mean": a["success_mean"], "source": "benchmarks/results/leaderboard.json",
                "tasks": {t: {"successes": v["successes"], "episodes": v["episodes"],
                              "composite_mean": v["composite_mean"]} for t, v in e["tasks"].items()}}
            continue
        if not (out / "bench.json").is_file():
            if split == "test" and not args.salt_file:
                print(f"{entry} ({split}): missing, and no --salt-file to run it", file=sys.stderr)
                continue
            salt = seeds.read_salt(args.salt_file, s) if split == "test" else None
            t0 = time.perf_counter()
            run.run(s, entry, split=split, salt=salt, out=out, workers=args.workers, quiet=True)
            print(f"{entry} ({split}): ran in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        doc = board.read(out)
        if doc["provenance"]["manifest"]["sha256"] != sha or doc["split"] != split:
            raise SystemExit(f"{out}: another suite or split than the default suite's {split}")
        a = doc["aggregate"]
        rows[f"{entry} {split}"] = {
            "entry": entry, "split": split, "mean": a["mean"], "mean_ci": a["mean_ci"], "iqm": a["iqm"],
            "success_mean": a["success_mean"], "commit": doc["provenance"]["commit"], "source": f"ftctrl bench run {entry}"
            + (" --split test" if split == "test" else ""),
            "tasks": {t: {"successes": v["successes"], "episodes": v["episodes"], "composite_mean": v["composite_mean"]}
                      for t, v in doc["tasks"].items()}}
    rec = {"suite": s.name, "version": s.spec.version, "manifest_sha256": sha, "results": rows}
    keep = Path(args.keep)
    a, b = keep / "anftsmc-bench_tuned-test", keep / "anftsmc-physics-test"
    if (a / "bench.json").is_file() and (b / "bench.json").is_file():  # paired on the same held-out episodes
        p = stats.paired(board.composites(board.read(a)), board.composites(board.read(b)))
        rec["paired_test"] = {"a": "anftsmc/bench_tuned", "b": "anftsmc/physics", "mean_difference": p["mean_difference"],
                              "mean_difference_ci": p["mean_difference_ci"], "p_a_better": p["p_a_better"],
                              "tasks": p["tasks"]}
    OUT.write_text(json.dumps(rec, indent=1) + "\n")
    for k, r in rows.items():
        print(f"{k:28s} mean composite {r['mean']:.3f} [{r['mean_ci'][0]:.3f}, {r['mean_ci'][1]:.3f}], "
              f"success {r['success_mean']:.2f}; " + ", ".join(f"{t} {v['successes']}/{v['episodes']}"
                                                         for t, v in r["tasks"].items()))
    print(table(rec))
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
