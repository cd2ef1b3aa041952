"""Screenshots of ftctrl's rerun recordings in the real rerun viewer, headless.

Makes the recordings (a run on both plants, an ideal-only run, the compare sweep, the fixed-time
sweep and the default gap ladder of physics_case1_anftsmc), opens each in a headless native
viewer (``rerun --headless``, driven through ``rerun.Viewer``), moves the time cursor to a few
times of the timeline, and writes what the viewer paints to ``docs/figures/viewer/*.png``
(palette PNGs, < 300 kB). It prints the problems each view reports (an empty view, a visualizer
error) and exits 1 if there are any.

Needs a Vulkan driver: a GPU, or Mesa's software rasterizer (``apt-get install -y
mesa-vulkan-drivers``; no display or Xvfb is needed in headless mode), rerun-sdk >= 0.46 and
Pillow (a dependency of matplotlib, in ``.[test]``). Not run in CI: the tests read the
recordings back instead. About a minute on two cores.

Run: ``.venv/bin/python benchmarks/viewer_screenshots.py [--out docs/figures/viewer] [--keep DIR] [--only NAME]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ftctrl import cli  # noqa: E402

# (name, how to make it, timeline, [(label, time)]): sim_time in s, run as an index
SHOTS = [
    ("run_both", ["run", "physics_case1_anftsmc"], "sim_time", [("t2s", 2.0), ("t9s", 9.5)]),
    ("run_ideal", ["run", "paper_case1_anftsmc", "--set", "control_dt=1.0e-3"], "sim_time", [("t1s", 1.0)]),
    ("sweep_compare", ["sweep", str(ROOT / "benchmarks" / "sweeps" / "compare.yaml"), "--workers", "2"], "run",
     [("run20", 20)]),
    ("sweep_fixed_time", ["sweep", str(ROOT / "benchmarks" / "sweeps" / "fixed_time.yaml"), "--workers", "2"], "run",
     [("run700", 700)]),
    ("gap_ladder", ["gap", "physics_case1_anftsmc"], "sim_time", [("t3s", 3.0), ("t10s", 10.0)]),
    ("run_tb3", ["run", "tb3_baseline_aicardi1995"], "sim_time", [("t4s", 4.0), ("t15s", 15.0)]),  # the README's newcomer run
]


def make(name: str, argv: list[str], work: Path) -> Path:
    """Run ftctrl to make the recording ``work/<name>.rrd``."""
    out = work / name
    rrd = work / f"{name}.rrd"
    extra: list[str] = []
    dropped: list[str] = []
    while True:
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = cli.main([*argv, *extra, "--out", str(out), "--rerun", f"save:{rrd}", "--quiet", "--overwrite"])
        bad = re.search(r"ladder rung (\w+):", err.getvalue())
        if code == 2 and argv[0] == "gap" and bad and len(dropped) < 3:
            # a rung this checkout cannot run yet (e.g. a setting another branch adds): the ladder without it
            dropped.append(bad.group(1))
            extra = ["--ladder", str(_ladder_without(work, dropped))]
            print(f"{name}: default ladder without rung {bad.group(1)} ({err.getvalue().strip()})")
            continue
        sys.stderr.write(err.getvalue())
        if code not in (0, 1):
            raise SystemExit(f"ftctrl {' '.join(argv)} exited {code}")
        return rrd


def _ladder_without(work: Path, rungs: list[str]) -> Path:
    import yaml

    from ftctrl.gap import LADDERS_DIR

    data = yaml.safe_load((LADDERS_DIR / "default.yaml").read_text())
    data["rungs"] = [r for r in data["rungs"] if r["name"] not in rungs]
    path = work / "ladder.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def small_png(png: bytes, path: Path) -> int:
    """Write ``png`` as a 256-colour PNG (the viewer's flat colours survive); returns its size."""
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    # octree keeps the small red failure markers red (median cut merged them into the orange plant)
    img.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(path, optimize=True)
    return path.stat().st_size


def wait_loaded(viewer, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while True:
        state = viewer.get_state()
        if not state.loading and state.recordings and any(r.timelines for r in state.recordings):
            return state
        if time.monotonic() > deadline:
            raise SystemExit("the viewer did not finish loading")
        time.sleep(0.3)


def main() -> int:
    import rerun as rr

    from ftctrl.recording import viewer_binary

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "viewer"))
    ap.add_argument("--keep", help="keep the recordings in this directory (default: a temporary one)")
    ap.add_argument("--size", default="1600x1000", help="viewer window size in points")
    ap.add_argument("--port", type=int, default=9877, help="port of the headless viewer (127.0.0.1)")
    ap.add_argument("--only", action="append", choices=[s[0] for s in SHOTS], help="only these recordings (repeatable)")
    args = ap.parse_args()
    shots = [s for s in SHOTS if not args.only or s[0] in args.only]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="ftctrl-shots-"))
    work.mkdir(parents=True, exist_ok=True)
    recordings = {name: make(name, argv, work) for name, argv, _, _ in shots}
    viewer = rr.Viewer.spawn(headless=True, port=args.port, hide_welcome_screen=True, executable_path=viewer_binary(),
                             extra_args=["--bind", "127.0.0.1", "--window-size", args.size])
    problems = 0
    try:
        for name, _, timeline, times in shots:
            if viewer.get_state().recordings:
                viewer.close("all")
            viewer.open(str(recordings[name]))
            state = wait_loaded(viewer)
            for v in state.views:
                for rep in v.reports:
                    problems += 1
                    print(f"{name}: view {v.name!r} ({v.origin}): {rep.severity}: {rep.summary}")
            for label, when in times:
                if timeline == "run":
                    viewer.set_time(timeline, sequence=int(when), play_state="paused")
                else:
                    viewer.set_time(timeline, duration=float(when), play_state="paused")
                time.sleep(5.0)  # let the viewer settle (and its start-up notice fade)
                path = out / f"{name}_{label}.png"
                size = small_png(viewer.take_screenshot(), path)
                print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} ({size / 1e3:.0f} kB)")
    finally:
        viewer.quit()
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
