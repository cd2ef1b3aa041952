"""Cost of the ownership checks (ftctrl/outputs/): SHA-256 of every file ftctrl writes, and of
every file it replaces or removes, against the run that writes them.

For each case the command runs twice into the same output directory (the second run replaces the
first's files, so it hashes the staged files and the files it replaces); the table gives the size
of the output, the wall time of the second run, the time SHA-256 takes over the same bytes (three
passes: new files, the replaced ones before the run, and again just before they are replaced),
and their ratio. Also the raw SHA-256 throughput of this machine on 64 MiB in memory. The cases
are interleaved and repeated; the best of each is reported.

Writes benchmarks/results/ownership.json and its section of docs/benchmarks.md (``--print-only``:
neither). Run: ``.venv/bin/python benchmarks/ownership.py [--repeats N] [--print-only]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _docs import write_section  # noqa: E402

from ftctrl import cli  # noqa: E402
from ftctrl.results import versions  # noqa: E402
from ftctrl.tables import markdown_table, text_table  # noqa: E402

CASES = [
    ("ideal, 12 s at control_dt 1e-4 (120,000 rows)", ["run", "paper_case1_anftsmc"]),
    ("both plants, 12 s at control_dt 1e-3", ["run", "physics_case1_anftsmc", "--plant", "both"]),
    ("MuJoCo, 60 s at control_dt 1e-3, --rerun save", ["run", "physics_side_push", "--plant", "mujoco", "--set",
                                                      "duration=60", "--rerun", "save"]),
]


def sha_throughput(n_bytes: int = 64 << 20) -> float:
    data = os.urandom(n_bytes)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        hashlib.sha256(data).hexdigest()
        best = min(best, time.perf_counter() - t0)
    return n_bytes / best


def hash_dir(d: Path) -> tuple[int, float]:
    """Bytes of ftctrl's files in ``d`` and the time to hash them once."""
    files = [p for p in d.rglob("*") if p.is_file() and not p.name.startswith(".ftctrl")]
    t0 = time.perf_counter()
    size = 0
    for p in files:
        b = p.read_bytes()
        size += len(b)
        hashlib.sha256(b).hexdigest()
    return size, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--print-only", action="store_true")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        best: dict[str, dict] = {}
        for _ in range(args.repeats):
            for label, argv in CASES:
                out = Path(tmp) / label.split(",")[0].replace(" ", "_")
                cli.main([*argv, "--out", str(out), "-q", "--overwrite"])
                t0 = time.perf_counter()
                cli.main([*argv, "--out", str(out), "-q"])  # replaces every file of the first
                wall = time.perf_counter() - t0
                size, t_hash = hash_dir(out)
                r = {"case": label, "bytes": size, "run_wall_s": wall, "hash_once_s": t_hash, "hash_share": 3 * t_hash / wall}
                if label not in best or r["run_wall_s"] < best[label]["run_wall_s"]:
                    best[label] = r
        rows = [best[label] for label, _ in CASES]
    thr = sha_throughput()
    head = ["case", "output MB", "run wall s", "SHA-256 once s", "3 passes / run"]
    table = [[r["case"], f"{r['bytes'] / 1e6:.1f}", f"{r['run_wall_s']:.2f}", f"{r['hash_once_s']:.3f}",
              f"{r['hash_share']:.3f}"] for r in rows]
    print(text_table(head, table))
    print(f"SHA-256 throughput: {thr / 1e6:.0f} MB/s")
    if args.print_only:
        return
    res = {"benchmark": "ownership", "command": "python benchmarks/ownership.py", "versions": versions(),
           "generated": f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC", "cpus": os.cpu_count(),
           "sha256_bytes_per_s": thr, "rows": rows}
    (ROOT / "benchmarks" / "results" / "ownership.json").write_text(json.dumps(res, indent=1) + "\n")
    worst = max(rows, key=lambda r: r["hash_share"])
    md = ["## Cost of the ownership checks", "",
          "Written by `benchmarks/ownership.py`. ftctrl records the size and SHA-256 of every file it writes "
          "in its marker and checks them before it replaces or removes a file (README, \"Where results go\"). "
          "Each case runs twice into one directory; the second run, timed, replaces every file of the first. "
          "Its hashing is at most three passes over the output's bytes (the staged files; the old files when "
          "checked before the run and again just before each is replaced), given here as a share of that run's "
          f"wall time. SHA-256 on this machine: {thr / 1e6:.0f} MB/s ({res['generated']}, {res['cpus']} CPUs).",
          "", markdown_table(head, table), "",
          f"The largest share is {worst['hash_share']:.1%} of the run ({worst['case']}); this is why the marker "
          "holds hashes rather than size and mtime alone (which a user's edit can keep)."]
    write_section("ownership", "\n".join(md))


if __name__ == "__main__":
    main()
