"""The leaderboard of several ``bench.json`` results, and their paired comparisons.

Results are comparable only when they were run on the same suite (equal manifest SHA-256) and
split, and cover the same seeds (a partial result of ``bench run --limit N`` only against one
with the same ``N``); :func:`load_results` refuses a mix in one line. Entries are ranked by the aggregate mean
composite (ties by IQM). Each entry is compared, paired on the same episodes, against the best
baseline other than itself (the best-ranked entry whose controller is one of :data:`BASELINES`).

A board may also be given held-out results (``--split test``) of some of its entries: the ranking
stays on the dev split (where every entry has a result), and each test result is shown beside its
dev entry (aggregate, success, dev - test), so over-fitting to the public dev seeds is visible
(an entry tuned on dev that drops on test). A test result without a dev result of the same
controller and preset is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..config import ConfigError
from ..tables import markdown_table, text_table
from . import stats

BASELINES = ("aicardi1995", "astolfi1996", "posq")


def read(path: str | Path) -> dict:
    p = Path(path)
    f = p / "bench.json" if p.is_dir() else p
    try:
        doc = json.loads(f.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(str(path), f"!is not a readable bench result ({getattr(err, 'strerror', None) or err})",
                          source="command line") from None
    if not isinstance(doc, dict) or doc.get("ftctrl_bench") != 1:
        raise ConfigError(str(path), "!is not a bench.json written by ftctrl bench run", source="command line")
    doc["_source"] = str(f)
    return doc


def label(doc: dict) -> str:
    c = doc["controller"]
    return f"{c['name']}/{c['preset']}" if not c.get("policy") else f"policy {c['policy']}"


def load_results(paths, mixed_splits: bool = False) -> list[dict]:
    """The results, checked to be on one suite (and one split unless ``mixed_splits``: a board's
    dev entries with test results beside them)."""
    docs = [read(p) for p in paths]
    if not docs:
        raise ConfigError("DIR", "at least one bench result", source="command line")
    ref = docs[0]
    for d in docs[1:]:
        if d["provenance"]["manifest"]["sha256"] != ref["provenance"]["manifest"]["sha256"]:
            raise ConfigError(d["_source"], f"!was run on another suite than {ref['_source']} (manifest SHA-256 differs); "
                              "results are comparable only on the same suite", source="command line")
        if d["split"] != ref["split"] and not mixed_splits:
            raise ConfigError(d["_source"], f"!is the {d['split']} split, {ref['_source']} the {ref['split']} split",
                              source="command line")
        if d.get("limit") != ref.get("limit"):
            raise ConfigError(d["_source"], f"!is {_extent(d)}, {ref['_source']} {_extent(ref)}: a partial result "
                              "(--limit) is ranked only against one on the same seeds", source="command line")
    return docs


def _extent(doc: dict) -> str:
    n = doc.get("limit")
    return f"partial (--limit {n}: the first {n} dev seeds of each task)" if n else "a full result"


def composites(doc: dict) -> dict[str, list[float]]:
    """Task -> composite per episode (index order), scored tasks only (no stress tier)."""
    stress = set(doc.get("stress_tasks") or [])
    out: dict[str, list] = {}
    for e in sorted(doc["episodes"], key=lambda e: (e["task"], e["index"])):
        if e["task"] not in stress:
            out.setdefault(e["task"], []).append(e["composite"])
    return out


def compare(a: dict, b: dict) -> dict:
    """The paired comparison of A against B (:func:`ftctrl.bench.stats.paired`)."""
    load_results([a["_source"], b["_source"]]) if "_source" in a and "_source" in b else None
    return stats.paired(composites(a), composites(b))


def ranked(docs: list[dict]) -> list[dict]:
    return sorted(docs, key=lambda d: (-d["aggregate"].get("mean", 0.0), -d["aggregate"].get("iqm", 0.0), label(d)))


def _held_out(d: dict) -> dict:
    """What the board shows of a test result: its aggregate and per-task successes (scores only)."""
    return {"source": d["_source"], "aggregate": d["aggregate"],
            "tasks": {t: {k: v[k] for k in ("episodes", "successes", "success_rate", "composite_mean")}
                      for t, v in d["tasks"].items()}}


def board(docs: list[dict]) -> dict:
    """The board's record: ranked entries, each with its paired comparison against the best baseline
    (and, where given, its test result beside it: module docstring)."""
    tests = {label(d): d for d in docs if d["split"] == "test"}
    dev = [d for d in docs if d["split"] != "test"]
    if dev and tests:
        for name, d in tests.items():
            if name not in {label(x) for x in dev}:
                raise ConfigError(d["_source"], f"!is a test result of {name}, which has no dev result on the board",
                                  source="command line")
        if sum(d["split"] == "test" for d in docs) != len(tests):
            raise ConfigError("DIR", "!one test result per entry", source="command line")
    else:
        tests = {}
    docs = ranked(dev or docs)
    base = [d for d in docs if d["controller"]["name"] in BASELINES]
    entries = []
    for rank, d in enumerate(docs, 1):
        ref = next((b for b in base if b is not d), None)
        cmp = stats.paired(composites(d), composites(ref)) if ref is not None else None
        entries.append({"rank": rank, "entry": label(d), "source": d["_source"], "aggregate": d["aggregate"],
                        "tasks": d["tasks"], "against": label(ref) if ref is not None else None, "paired": cmp})
        if label(d) in tests:
            entries[-1]["test"] = _held_out(tests[label(d)])
    first = docs[0]
    rec = {"suite": first["provenance"]["manifest"]["suite"], "version": first["provenance"]["manifest"]["version"],
           "manifest_sha256": first["provenance"]["manifest"]["sha256"], "split": first["split"], "entries": entries}
    if first.get("limit"):  # partial results (bench run --limit N; load_results refuses to mix them with full ones)
        rec["limit"] = first["limit"]
    return rec


def _ci(v, ci) -> str:
    return f"{v:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def markdown(rec: dict, top: int | None = None) -> str:
    """The board as Markdown: the ranking with intervals, per-task success, the paired comparisons."""
    entries = rec["entries"][:top] if top else rec["entries"]
    tasks = list(entries[0]["tasks"]) if entries else []
    head = ["rank", "controller", "mean composite [95 % CI]", "IQM [95 % CI]", "success", "optimality gap"]
    rows = []
    for e in entries:
        a = e["aggregate"]
        rows.append([str(e["rank"]), f"`{e['entry']}`", _ci(a["mean"], a["mean_ci"]), _ci(a["iqm"], a["iqm_ci"]),
                     f"{a.get('success_mean', 0.0):.2f}", f"{a['optimality_gap']:.3f}"])
    out = [partial_note(rec) + f"Suite `{rec['suite']}` version {rec['version']}, {rec['split']} split (manifest "
           f"`{rec['manifest_sha256'][:12]}`). Composite in [0, 1]: success x the weighted mean of the time, bound, "
           "effort and chattering scores; intervals: stratified bootstrap over episodes within tasks; the stress tier "
           "is left out of the aggregates.", "", markdown_table(head, rows)]
    if not top:
        out += held_out(rec)
    if top:
        return "\n".join(out)
    head2 = ["controller", *[f"`{t}`" + (" (stress)" if entries[0]["tasks"][t].get("stress") else "") for t in tasks]]
    rows2 = [[f"`{e['entry']}`", *[f"{e['tasks'][t]['successes']}/{e['tasks'][t]['episodes']}" + _test_cell(e, t)
                                   for t in tasks]] for e in entries]
    out += ["", "Successes per task (episodes settled within the task's tolerance, no failure"
            + ("; in parentheses the test split's, where run" if any(e.get("test") for e in entries) else "") + "):", "",
            markdown_table(head2, rows2)]
    head3 = ["controller", "against", "mean difference [95 % CI]", "P(better)", "tasks with Wilcoxon p < 0.05"]
    rows3 = []
    for e in entries:
        p = e["paired"]
        if p is None:
            continue
        sig = [t for t, v in p["tasks"].items() if v["wilcoxon_p"] < 0.05]
        rows3.append([f"`{e['entry']}`", f"`{e['against']}`", _ci(p["mean_difference"], p["mean_difference_ci"]),
                      f"{p['p_a_better']:.2f}", ", ".join(f"`{t}`" for t in sig) or "none"])
    out += ["", "Paired against the best baseline (composite differences on the same episodes):", "",
            markdown_table(head3, rows3)]
    return "\n".join(out)


def partial_note(rec: dict) -> str:
    """The board's first words when its results are partial (``bench run --limit N``), else nothing."""
    n = rec.get("limit")
    return (f"**Partial results** (`--limit {n}`: the first {n} dev seeds of each task, a quick check; not comparable "
            "with a full board). ") if n else ""


def _test_cell(e: dict, task: str) -> str:
    t = (e.get("test") or {}).get("tasks", {}).get(task)
    return f" (test {t['successes']}/{t['episodes']})" if t else ""


def held_out(rec: dict) -> list[str]:
    """The dev-against-test table of the entries that have a test result (Markdown lines; none if none)."""
    held = [e for e in rec["entries"] if e.get("test")]
    if not held:
        return []
    head = ["controller", "dev mean composite [95 % CI]", "test mean composite [95 % CI]", "dev - test",
            "dev success", "test success"]
    rows = []
    for e in held:
        a, b = e["aggregate"], e["test"]["aggregate"]
        rows.append([f"`{e['entry']}`", _ci(a["mean"], a["mean_ci"]), _ci(b["mean"], b["mean_ci"]),
                     f"{a['mean'] - b['mean']:+.3f}", f"{a.get('success_mean', 0.0):.2f}",
                     f"{b.get('success_mean', 0.0):.2f}"])
    return ["", "Dev against held-out test seeds (the test split's episodes are drawn from the maintainers' salt; "
            "a large positive dev - test means the entry fits the public dev seeds, not the tasks):", "",
            markdown_table(head, rows)]


def compare_text(a: dict, b: dict, p: dict) -> str:
    head = ["task", "mean difference", "P(A better)", "Wilcoxon p"]
    rows = [[t, f"{v['mean_difference']:+.4f}", f"{v['p_a_better']:.2f}", f"{v['wilcoxon_p']:.3g}"]
            for t, v in p["tasks"].items()]
    lo, hi = p["mean_difference_ci"]
    return "\n".join([f"A = {label(a)}, B = {label(b)} ({a['split']} split, paired on the same episodes)",
                      text_table(head, rows),
                      f"mean difference A - B: {p['mean_difference']:+.4f} [{lo:+.4f}, {hi:+.4f}] (95 %, stratified bootstrap); "
                      f"P(A > B) = {p['p_a_better']:.2f}"])
