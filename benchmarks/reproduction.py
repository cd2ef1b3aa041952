"""Regenerate the committed reproduction report: docs/reproduction.md is `ftctrl report paper`'s REPORT.md.

Runs ``ftctrl report paper`` (in process, with its progress display) into a temporary directory,
then installs what the docs show:

- ``REPORT.md`` as ``docs/reproduction.md`` and its record ``report.json`` as
  ``docs/reproduction.json`` (``tests/test_docs_report.py`` rebuilds the text from the record and
  fails when the two differ, apart from the timestamp);
- its figures as ``docs/figures/<run>/`` and ``docs/figures/report/`` (the paths REPORT.md uses);
- README's generated blocks ("What it finds", and the physics section's "Why, effect by effect")
  from ``docs/reproduction.json`` and ``benchmarks/results/*.json`` (:mod:`ftctrl.report.findings`).

Run: ``.venv/bin/python benchmarks/reproduction.py [--workers N]`` (about 4-5 min on 2 cores), or
``--readme-only`` to regenerate only README's findings from the recorded files (seconds; after a
benchmark script rewrote its results), or ``--text-only`` to rebuild docs/reproduction.md from
docs/reproduction.json and README's findings (seconds; after a change to the report's wording, no run).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ftctrl import report  # noqa: E402
from ftctrl.report import findings  # noqa: E402


def install(out: Path) -> None:
    """Copy a finished report directory's text, record and figures into docs/."""
    docs = ROOT / "docs"
    shutil.copyfile(out / "REPORT.md", docs / "reproduction.md")
    shutil.copyfile(out / report.RECORD, docs / "reproduction.json")
    for d in sorted((out / "figures").iterdir()):
        if d.is_dir():
            target = docs / "figures" / d.name
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(d, target)


def write_readme() -> None:
    readme = ROOT / "README.md"
    rec = report.load_record(ROOT / "docs" / "reproduction.json")
    readme.write_text(findings.update(readme.read_text(), rec, findings.load_bench(ROOT / "benchmarks" / "results")))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: one per CPU)")
    ap.add_argument("--readme-only", action="store_true", help="only regenerate README's findings from the recorded files")
    ap.add_argument("--text-only", action="store_true",
                    help="rebuild docs/reproduction.md from docs/reproduction.json (no run), then README's findings")
    args = ap.parse_args()
    if args.text_only:
        record = report.load_record(ROOT / "docs" / "reproduction.json")
        (ROOT / "docs" / "reproduction.md").write_text(report.build_report(record))
        print("wrote docs/reproduction.md from docs/reproduction.json")
    elif not args.readme_only:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "paper"
            report.write_paper_report(out, workers=args.workers)
            install(out)
        t = report.load_record(ROOT / "docs" / "reproduction.json")["timing"]
        print(f"ftctrl report paper: {t['total_s']:.0f} s ({t['workers']} workers on {t['cpus']} CPUs); "
              "wrote docs/reproduction.md, docs/reproduction.json, docs/figures/")
    write_readme()
    print("wrote README.md (What it finds)")


if __name__ == "__main__":
    main()
