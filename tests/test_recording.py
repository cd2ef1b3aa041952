"""Rerun output: a saved recording read back with rerun's own reader matches the run, and its
views are built from what was logged (what a person sees in the viewer, checked by structure)."""

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pyarrow.parquet as pq
import pytest
import rerun as rr
from docs_commands import default_sigint, slowness

from ftctrl import cli
from ftctrl.recording import parse_mode, serve_address, viewer_can_start


def read(path):
    """{entity: {component column: [(time index or None, value), ...]}} of the recording store,
    chunks in file order (time index: ns on sim_time, the sequence number on run)."""
    out = {}
    for ch in rr.chunk.RrdReader(str(path)).stream():
        rb = ch.to_record_batch()
        tl = next((c for c in ("sim_time", "run") if c in rb.schema.names), None)
        idx = rb.column(tl).cast("int64").to_pylist() if tl else [None] * rb.num_rows
        for name in rb.schema.names:
            if name.startswith("rerun.controls") or name in ("sim_time", "run", "log_time"):
                continue
            out.setdefault(ch.entity_path, {}).setdefault(name, []).extend(zip(idx, rb.column(name).to_pylist()))
    return out


def series(data, entity):
    """(times [s], values (n, k)) of a Scalars entity, sorted by time."""
    rows = sorted((t, v) for t, v in data[entity]["Scalars:scalars"] if t is not None)
    return np.array([t for t, _ in rows]) * 1e-9, np.array([v for _, v in rows], dtype=float)


def series_names(data, entity):
    return data[entity]["SeriesLines:names"][-1][1]


def blueprint(path):
    """{view entity: {"class", "origin", "name", "range", "legend"}} of the (one) stored blueprint."""
    reader = rr.chunk.RrdReader(str(path))
    (bp,) = reader.blueprints()
    views = {}
    for ch in reader.stream(store=bp):
        rb = ch.to_record_batch()
        m = re.match(r"/view/([0-9a-f-]+)(/(\w+))?$", ch.entity_path)
        if not m:
            continue
        v = views.setdefault(m.group(1), {})
        last = {c: rb.column(c).to_pylist()[-1] for c in rb.schema.names if c.split(":")[0] in (
            "ViewBlueprint", "ScalarAxis", "PlotLegend", "TimeAxis")}
        if m.group(3) is None:
            origin = "/" + last["ViewBlueprint:space_origin"][0].lstrip("/")
            v.update(cls=last["ViewBlueprint:class_identifier"][0], origin=origin, name=last["ViewBlueprint:display_name"][0])
        elif m.group(3) == "ScalarAxis":
            v["range"] = last["ScalarAxis:range"][0]
        elif m.group(3) == "PlotLegend":
            v["legend"] = last["PlotLegend:corner"][0]
        elif m.group(3) == "TimeAxis" and "TimeAxis:view_range" in last:
            v["time"] = last["TimeAxis:view_range"][0]
    return views


def md_cells(line: str) -> int:
    """Cells of a Markdown table row (escaped pipes are not separators)."""
    return len(re.split(r"(?<!\\)\|", line.strip().strip("|")))


def test_saved_recording_has_paths_values_and_blueprint(tmp_path):
    rrd = tmp_path / "run.rrd"
    out = tmp_path / "out"
    code = cli.main(["run", "physics_side_push", "--set", "duration=4.5", "--out", str(out), "--rerun", f"save:{rrd}"])
    assert code in (0, 1)
    data = read(rrd)
    for plant in ("ideal", "mujoco"):
        for p in (f"/world/{plant}/robot", f"/world/{plant}/robot/chassis", f"/world/{plant}/robot/wheel_l",
                  f"/world/{plant}/robot/wheel_r", f"/world/{plant}/path", f"/series/states/{plant}",
                  f"/series/inputs/{plant}", f"/series/estimates/{plant}"):
            assert p in data, p
    for p in ("/series/slip/mujoco", "/series/torques/mujoco", "/series/wheels/mujoco", "/world/floor", "/world/target",
              "/docs/scenario", "/docs/metrics", "/events", "/series/inputs/T1"):
        assert p in data, p
    # logged values equal the run's time series (control_dt = 1 ms: every row is logged), one
    # named series per column
    for plant in ("ideal", "mujoco"):
        tab = pq.read_table(out / plant / "timeseries.parquet")
        for group, sig in (("states", "x"), ("states", "theta"), ("inputs", "u1"), ("sliding", "sigma")):
            t, v = series(data, f"/series/{group}/{plant}")
            names = series_names(data, f"/series/{group}/{plant}")
            j = next(i for i, n in enumerate(names) if n.split(" ")[0] == sig)
            np.testing.assert_allclose(t, tab.column("t").to_numpy(), atol=1e-9)
            np.testing.assert_array_equal(v[:, j] if v.ndim > 1 else v, tab.column(sig).to_numpy())
    t, _ = series(data, "/series/inputs/T1")
    assert t.tolist() == [4.0]  # the T1 marker sits at T1
    views = blueprint(rrd)
    assert sum(v["cls"] == "TimeSeries" for v in views.values()) >= 5
    assert json.loads((out / "summary.json").read_text())["runs"][1]["plant"] == "mujoco"


def test_metrics_document_is_a_markdown_table_that_renders_and_explains_itself(tmp_path, capsys):
    # the headers |z12|@T1, peak|u0|, peak|u1| hold pipes: escaped, or the table has more header
    # cells than divider cells and the viewer shows raw text
    rrd = tmp_path / "r.rrd"
    assert cli.main(["run", "paper_case1_anftsmc", "--set", "control_dt=1.0e-3", "--out", str(tmp_path / "o"),
                     "--rerun", f"save:{rrd}"]) == 0
    text = read(rrd)["/docs/metrics"]["TextDocument:text"][-1][1][0]
    lines = text.splitlines()
    heads = [i for i, line in enumerate(lines) if line.startswith("|") and not lines[i - 1].startswith("|")]
    columns = []
    for head in heads:  # the run table split to fit the panel: each table renders, none wider than 6 cells
        assert re.fullmatch(r"\|(---\|)+", lines[head + 1])
        n = md_cells(lines[head])
        assert n == md_cells(lines[head + 1]) == md_cells(lines[head + 2]) <= 6
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", lines[head].strip().strip("|"))]
        assert cells[0] == "plant"  # each names its rows
        columns += cells[1:]
    assert len(heads) >= 2 and len(columns) == len(set(columns)) == 11  # every column of the run table, once
    head = heads[0]
    # the run never settles (y stays near 1): said plainly, and the columns are explained
    assert "never settled" in lines[head + 2] and "bound[s]" in text and "energy" in text.split("\n\n", 1)[1]
    out = capsys.readouterr().out
    assert "never settled" in out and "|z12|@T1: max(|z1|, |z2|)" in out and "theta_f [rad]" in out


def test_path_is_logged_progressively(tmp_path):
    # the path so far, at least once per simulated second from the start (it was once per
    # 10,000 rows: first at 9.99 s of a 12 s run at 1 kHz); it grows and ends at the last pose
    rrd = tmp_path / "p.rrd"
    out = tmp_path / "o"
    assert cli.main(["run", "paper_case1_anftsmc", "--set", "control_dt=1.0e-3", "--out", str(out), "--rerun",
                     f"save:{rrd}"]) == 0
    rows = sorted((t, v) for t, v in read(rrd)["/world/ideal/path"]["LineStrips3D:strips"] if t is not None)
    times = np.array([t for t, _ in rows]) * 1e-9
    assert times[0] <= 1.0 and np.max(np.diff(times)) <= 1.0 and times[-1] >= 12.0 - 1e-3 - 1.0
    lengths = [len(v[0]) for _, v in rows]
    assert lengths == sorted(lengths) and lengths[-1] > 100
    tab = pq.read_table(out / "ideal" / "timeseries.parquet")
    x, y = tab.column("x").to_numpy(), tab.column("y").to_numpy()
    end = np.array(rows[-1][1][0][-1][:2])
    assert np.hypot(*(end - (x[-1], y[-1]))) < 0.05
    mid = next(v[0] for t, v in rows if t * 1e-9 >= 6.0)  # the path at 6 s ends where the robot was then
    k = int(np.searchsorted(tab.column("t").to_numpy(), 6.0))
    assert np.hypot(mid[-1][0] - x[k], mid[-1][1] - y[k]) < 0.05


def test_ideal_only_run_has_no_empty_view(tmp_path):
    # the blueprint is built from what was logged: no wheel, torque or slip panels without a
    # physics plant, and every view's origin holds data
    rrd = tmp_path / "i.rrd"
    assert cli.main(["run", "paper_case2_defoort", "--set", "duration=1.0", "--set", "control_dt=1.0e-3", "--out",
                     str(tmp_path / "o"), "--rerun", f"save:{rrd}"]) == 0
    data = read(rrd)
    views = blueprint(rrd)
    origins = {v["origin"] for v in views.values()}
    assert not origins & {"/series/wheels", "/series/torques", "/series/slip", "/series/estimates"}
    assert {"/series/states", "/series/inputs", "/world", "/docs/metrics"} <= origins
    for v in views.values():
        held = [e for e in data if e == v["origin"] or e.startswith(v["origin"] + "/")]
        assert held, v
        if v["cls"] == "TimeSeries":  # finite values, not only styling
            assert any(np.isfinite(series(data, e)[1]).any() for e in held if "Scalars:scalars" in data[e]), v


def test_panels_are_readable_and_a_failure_is_marked(tmp_path):
    # the MuJoCo run of physics_case1_anftsmc fails at 9.45 s with tan(theta) blowing up (z2 ~
    # 350 in its last rows): an event and a marker where the series stop, and the panel's range
    # leaves the spike out instead of flattening everything; one hue per column of a panel
    rrd = tmp_path / "f.rrd"
    out = tmp_path / "o"
    assert cli.main(["run", "physics_case1_anftsmc", "--out", str(out), "--rerun", f"save:{rrd}"]) == 1
    data = read(rrd)
    fail_t = json.loads((out / "summary.json").read_text())["runs"][1]["failure"]["t"]
    events = [v[0] for _, v in data["/events"]["TextLog:text"]]
    assert any("[mujoco] FAILED" in e for e in events)
    t_mark, _ = series(data, "/series/chained/failure/mujoco")
    t_last = series(data, "/series/chained/mujoco")[0][-1]
    assert t_mark.tolist() == [t_last] and abs(t_last - fail_t) < 2e-3  # the series stop at the failure
    assert "/world/mujoco/failure" in data
    _, z = series(data, "/series/chained/mujoco")
    names = series_names(data, "/series/chained/mujoco")
    z2 = z[:, [n.split(" ")[0] for n in names].index("z2")]
    views = {v["origin"]: v for v in blueprint(rrd).values()}
    lo, hi = views["/series/chained"]["range"]
    assert np.nanmax(z2) > 100 and hi < 0.2 * np.nanmax(z2)  # the spike is off the panel
    assert lo <= np.nanmin(z[: len(z) // 2]) and hi >= np.nanmax(z[: len(z) // 2])  # the run before it is on it
    for g in ("states", "inputs", "chained"):
        assert views[f"/series/{g}"]["legend"] == 2  # RightTop: away from the start, where signals are large
        for plant in ("ideal", "mujoco"):
            colours = data[f"/series/{g}/{plant}"]["SeriesLines:colors"][-1][1]
            assert len(set(colours)) == len(colours)  # x, y, theta: distinct hues, not shades
    ideal = data["/series/states/ideal"]["SeriesLines:colors"][-1][1]
    physics = data["/series/states/mujoco"]["SeriesLines:colors"][-1][1]
    assert ideal != physics  # plants told apart too (the ideal ghost paler and thinner)
    # every event has its own level: T1 is information, the failure an error that names its plant
    texts = [v[0] for _, v in data["/events"]["TextLog:text"]]
    levels = [v[0] for _, v in data["/events"]["TextLog:level"]]
    assert len(texts) == len(levels)
    level = dict(zip(texts, levels))
    assert [level[t] for t in texts if t.startswith("T1 = 4 s")] == ["INFO"]
    assert [level[t] for t in texts if "FAILED" in t] == ["ERROR"]
    assert all(level[t] == "INFO" for t in texts if "FAILED" not in t)
    # the failure is named after its plant where it is marked: the plots' legend and the 3D label
    name = f"mujoco failed at {fail_t:.3g} s"
    assert data["/series/chained/failure/mujoco"]["SeriesPoints:names"][-1][1] == [name]
    assert data["/world/mujoco/failure"]["Points3D:labels"][-1][1] == [name]
    # the robot's own label sits above it and goes when the failure's marker takes over
    shown = {p: sorted(data[f"/world/{p}/robot/label"]["Points3D:show_labels"], key=lambda r: r[0]) for p in ("ideal", "mujoco")}
    assert all(str(v) in ("True", "[True]") for _, v in shown["ideal"])
    assert str(shown["mujoco"][-1][1]) in ("False", "[False]")
    assert shown["mujoco"][-1][0] * 1e-9 == pytest.approx(fail_t)
    # labels clear of the chassis as the default eye sees it: a label is drawn at a fixed pixel size
    # below its point, so the point stands higher in a larger scene (the floor spans it, 1 m more
    # each side); the robot's label (re-logged at the end, for the whole scene) and the failure's
    # marker at the same height
    half = data["/world/floor"]["Boxes3D:half_sizes"][-1][1][0][0] - 1.0
    z_fail = data["/world/mujoco/failure"]["Points3D:positions"][-1][1][0][2]
    z_label = data["/world/ideal/robot/label"]["Points3D:positions"][-1][1][0][2]  # relative to the robot (at the wheel radius)
    chassis_top = 2 * data["/world/ideal/robot/chassis"]["Boxes3D:half_sizes"][-1][1][0][2]
    assert half > 2.0 and z_fail >= 0.25 * half > 2 * chassis_top
    assert z_label + data["/world/ideal/robot/wheel_l/geom"]["Cylinders3D:radii"][-1][1][0] == pytest.approx(z_fail, abs=1e-6)
    # one colour scheme: a plant keeps its hue in 3D and in the plots; red is for failures alone
    def rgb(c):
        return np.array([(c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255], dtype=float)

    red = np.array([230.0, 40.0, 40.0])
    for plant in ("ideal", "mujoco"):
        robot = rgb(data[f"/world/{plant}/robot/chassis"]["Boxes3D:colors"][-1][1][0])
        for e in data:
            if e.startswith("/series/") and e.endswith(f"/{plant}") and "SeriesLines:colors" in data[e]:
                cols = [rgb(c) for c in data[e]["SeriesLines:colors"][-1][1]]
                assert np.linalg.norm(cols[0] - robot) < 1.0, e  # the first column in the plant's own colour
                assert all(np.linalg.norm(c - red) > 80 for c in cols), e
    # every panel spans the whole run, the MuJoCo-only ones too (they ended at the failure), and
    # more on the right, where the legend sits over no data: the widest legend (about 6 px a
    # character and 40 px more, of the 925 px a time series gets in a 1600 px wide viewer) starts
    # right of the run's end
    spans = {o: v.get("time") for o, v in views.items() if v["cls"] == "TimeSeries"}
    assert {"/series/slip", "/series/torques", "/series/traction"} <= set(spans)
    entries = [n for e, cols in data.items() if e.startswith("/series/") for c in ("SeriesLines:names", "SeriesPoints:names")
               for n in (cols[c][-1][1] if c in cols else [])]
    share = (6.0 * max(len(n) for n in entries) + 40.0) / 925.0
    assert "mujoco failed at 9.45 s" in entries and "x ideal" in entries  # no unit in the legend: the title has it
    assert all(t is not None and t["start"] == 0 and t["end"] * (1 - share) >= 12e9 for t in spans.values()), spans
    assert len({t["end"] for t in spans.values()}) == 1  # one time scale for the panels stacked above each other
    # the failure's marker inside its panel (not half cut off at an edge)
    for o, v in views.items():
        if f"{o}/failure/mujoco" in data and "range" in v:
            (_, y), (lo, hi) = data[f"{o}/failure/mujoco"]["Scalars:scalars"][-1], v["range"]
            assert lo + 0.03 * (hi - lo) <= y[0] <= hi - 0.03 * (hi - lo), o
    # within a panel every column of either plant has a colour of its own
    for g in ("states", "wheels", "velocities", "slip"):
        cols = [rgb(c) for p in ("ideal", "mujoco") if f"/series/{g}/{p}" in data
                for c in data[f"/series/{g}/{p}"]["SeriesLines:colors"][-1][1]]
        assert len(cols) >= 3 and min(np.linalg.norm(a - b) for i, a in enumerate(cols) for b in cols[i + 1:]) > 40, g
    # traction: a reference line at 1 (above it the wheels cannot carry the demand)
    _, limit = series(data, "/series/traction/limit")
    assert limit.ravel().tolist() == [1.0, 1.0]


def test_spawn_without_viewer_falls_back_to_saving(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not viewer_can_start()[0]
    out = tmp_path / "out"
    code = cli.main(["run", "minimal", "--set", "duration=0.5", "--set", "control_dt=1.0e-3", "--out", str(out),
                     "--rerun", "spawn"])
    assert code == 0
    err = [x for x in capsys.readouterr().err.strip().splitlines() if not x.startswith("warning:")]  # T1 > duration
    assert len(err) == 1 and "cannot start a viewer" in err[0] and "recording.rrd" in err[0]
    data = read(out / "recording.rrd")
    assert "/world/ideal/robot" in data
    t, _ = series(data, "/series/states/ideal")
    assert len(t) == pq.read_table(out / "ideal" / "timeseries.parquet").num_rows == 500  # nothing lost


def test_decimation_above_one_kilohertz(tmp_path):
    rrd = tmp_path / "d.rrd"
    assert cli.main(["run", "minimal", "--set", "duration=0.5", "--out", str(tmp_path / "o"), "--rerun", f"save:{rrd}"]) == 0
    t, _ = series(read(rrd), "/series/inputs/ideal")
    tab = pq.read_table(tmp_path / "o" / "ideal" / "timeseries.parquet")
    assert tab.num_rows == 5000 and len(t) == 500  # control_dt = 1e-4: every 10th row
    np.testing.assert_allclose(t, tab.column("t").to_numpy()[::10], atol=1e-9)


def test_recording_is_not_fragmented(tmp_path):
    # rows go out in large columns: a few chunks per entity, not one per block of rows
    rrd = tmp_path / "c.rrd"
    assert cli.main(["run", "minimal", "--set", "duration=12.0", "--out", str(tmp_path / "o"), "--rerun", f"save:{rrd}"]) == 0
    chunks = [ch.entity_path for ch in rr.chunk.RrdReader(str(rrd)).stream()]
    assert chunks.count("/series/states/ideal") <= 4 and len(chunks) < 60


@pytest.mark.parametrize("mode", ["connect:", "viewer", "save:", "saves", "serve:", "serve:host:0", "serve:h:99999", "serve:h:x"])
def test_bad_rerun_mode_is_bad_input(mode, tmp_path, capsys):
    with pytest.raises(ValueError):
        parse_mode(mode)
    assert cli.main(["run", "minimal", "--rerun", mode, "--out", str(tmp_path / "o")]) == 2
    assert "--rerun" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_serve_address():
    assert serve_address(None) == ("127.0.0.1", 9090)
    assert serve_address("0.0.0.0") == ("0.0.0.0", 9090)
    assert serve_address("127.0.0.1:8123") == ("127.0.0.1", 8123)


def _listeners(port: int) -> set[str]:
    """Local addresses listening on ``port`` (Linux /proc/net/tcp)."""
    out = set()
    for line in open("/proc/net/tcp").read().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        host, p = local.split(":")
        if state == "0A" and int(p, 16) == port:
            out.add(socket.inet_ntoa(bytes.fromhex(host)[::-1]))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/net/tcp")
def test_serve_prints_the_real_port_binds_localhost_and_serves_until_interrupted(tmp_path):
    # the asked web port is taken: rerun moves the viewer and ftctrl prints where it went; both
    # servers listen on 127.0.0.1 only; without a terminal the run's results come when it ends
    # and the viewer keeps serving until SIGINT, which stops it cleanly
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    port = taken.getsockname()[1]
    cmd = [sys.executable, "-m", "ftctrl", "run", "minimal", "--set", "duration=0.5", "--set", "control_dt=1.0e-3",
           "--out", str(tmp_path / "o"), "--rerun", f"serve:127.0.0.1:{port}"]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"}, preexec_fn=default_sigint)  # Ctrl-C works
    try:
        err = []
        deadline = time.monotonic() + 60 * slowness()  # seconds of the benchmark machine, scaled to this one
        while not any("still serving" in e for e in err) and time.monotonic() < deadline and proc.poll() is None:
            err.append(proc.stderr.readline())
        url = next(re.search(r"open (http://\S+)", e).group(1) for e in err if "open http" in e)
        web = int(re.match(r"http://127\.0\.0\.1:(\d+)/", url).group(1))
        grpc = int(re.search(r"%3A(\d+)%2Fproxy", url).group(1))
        assert web != port and f"port {port} was taken" in "".join(err)
        with urllib.request.urlopen(url, timeout=10) as resp:  # the URL printed is served
            assert resp.status == 200
        assert _listeners(web) == {"127.0.0.1"} and _listeners(grpc) == {"127.0.0.1"}
        printed = []  # the results came when the run ended, before any interrupt
        while not any(line.startswith("wrote ") for line in printed):
            printed.append(proc.stdout.readline())
        time.sleep(6.0)  # still serving well after the run (it used to exit about 5 s later)
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        out, tail = proc.communicate(timeout=20 * slowness())
    finally:
        if proc.poll() is None:
            proc.kill()
        taken.close()
    assert proc.returncode == 0
    # a clean stop: the stream flushed and disconnected before the server goes (no rerun SDK
    # "ERROR ... gRPC connection severed" / "Write messages call failed" lines), no traceback
    tail = re.sub(r"\x1b\[[0-9;]*m", "", tail)  # rerun colours its log lines
    assert not re.search(r"\bERROR\b|Traceback", tail), tail
    assert any("settle[s]" in line for line in printed)
    assert not _listeners(web) and not _listeners(grpc)  # the server went with ftctrl


SWEEP = """name: views
base: {base}
set: {{duration: 7.0, control_dt: 1.0e-3, disturbance.preset: none}}
{extra}axes:
  - grid: {{controller.name: [anftsmc, defoort2016]}}
  - list:
      - {{initial.x: 1.0, initial.y: 1.0, initial.theta: 0.4636476}}
      - {{initial.x: 3.0, initial.y: -2.0, initial.theta: 0.2}}
      - {{initial.x: -1.5, initial.y: 2.5, initial.theta: -0.3}}
"""
POSES = [(1.0, 1.0), (3.0, -2.0), (-1.5, 2.5)]


def run_sweep(tmp_path, extra=""):
    from pathlib import Path

    base = Path(__file__).resolve().parents[1] / "scenarios" / "paper_case1_anftsmc.yaml"
    p = tmp_path / "views.yaml"
    p.write_text(SWEEP.format(base=base, extra=extra))
    out, rrd = tmp_path / "out", tmp_path / "sweep.rrd"
    assert cli.main(["sweep", str(p), "--out", str(out), "--rerun", f"save:{rrd}", "--quiet"]) == 0
    return rrd, pq.read_table(out / "results.parquet").to_pylist()


def labels_at(data, entity):
    """[(position, text)] of a labelled Points2D entity (its last row)."""
    pos = data[entity]["Points2D:positions"][-1][1]
    txt = data[entity]["Points2D:labels"][-1][1]
    return list(zip([tuple(p) for p in pos], txt))


def test_sweep_views_are_the_right_way_up_and_show_each_run(tmp_path):
    rrd, rows = run_sweep(tmp_path)
    data = read(rrd)
    # initial poses: x to the right and y up, by construction (2D views draw y downwards, so the
    # chart negates y; ViewCoordinates would be ignored): the pose with the larger y is higher
    drawn = [tuple(p) for p in data["/sweep/initial/poses"]["Arrows2D:origins"][-1][1]]
    assert len(drawn) == 3
    for (xa, ya), (Xa, Ya) in zip(POSES, drawn):
        for (xb, yb), (Xb, Yb) in zip(POSES, drawn):
            assert np.sign(Xa - Xb) == np.sign(xa - xb) and np.sign(Ya - Yb) == -np.sign(ya - yb)
    ticks = [(p, float(t)) for p, t in labels_at(data, "/sweep/initial/axes/labels") if p[0] < 0 and re.fullmatch(r"-?[\d.]+", t)]
    assert len(ticks) >= 3 and all((a[1] - b[1]) * (a[0][1] - b[0][1]) < 0 for a in ticks for b in ticks if a[1] != b[1])
    # settling time against |z(0)|: a longer settling time is drawn higher, in a labelled chart
    settled = [r for r in rows if r["settling_time"] is not None]
    assert len(settled) >= 2 and len(settled) < len(rows)  # Defoort settles here, ANFTSMC not
    pts = data["/sweep/settling/ideal/defoort2016/runs"]["Points2D:positions"][-1][1]
    ys = sorted((r["settling_time"], -p[1]) for r, p in zip([r for r in rows if r["controller.name"] == "defoort2016"], pts))
    assert [b for _, b in ys] == sorted(b for _, b in ys)
    assert any("settling time [s]" == t for _, t in labels_at(data, "/sweep/settling/axes/labels"))
    assert any(t.startswith("bound ") for _, t in labels_at(data, "/sweep/settling/bound_labels"))
    # each run's outcome, per series (plant / controller): a lane each, the state at the run index
    for r in rows:
        states = dict(data[f"/ideal/{r['controller.name']}"]["StateChange:state"])  # the lane's label: the series
        want = "failed" if r["status"] != "ok" else ("settled" if r["settling_time"] is not None else "not settled")
        assert states[r["index"]] == [want]
    # the timeline ends at the last run: an index past it showed the last run's document under its number
    last = max(t for comps in data.values() for rows_ in comps.values() for t, _ in rows_ if t is not None)
    assert last == len(rows) - 1
    # a count per pose, a marker per run around it
    counts = [t for _, t in labels_at(data, "/sweep/initial/counts")]
    assert sorted(counts) == sorted(f"settled {sum(1 for r in rows if r['initial.x'] == x and r['settling_time'] is not None)}/2"
                                    for x, _ in POSES)
    assert sum(len(data[f"/sweep/initial/ideal/{c}"]["Points2D:positions"][-1][1]) for c in ("anftsmc", "defoort2016")) == 6
    # the run under the cursor: one document per run index, with its configuration
    docs = dict(data["/docs/run"]["TextDocument:text"])
    assert sorted(docs) == [r["index"] for r in rows]
    for r in rows:
        text = docs[r["index"]][0]
        assert r["run_id"] in text and r["controller.name"] in text and "```yaml" in text and "initial:" in text
        assert all(md_cells(line) <= 5 for line in text.splitlines() if line.startswith("|"))  # fits its column
    # few chunks: each entity once (and once more for its static style), not once per chunk of runs
    chunks = [ch.entity_path for ch in rr.chunk.RrdReader(str(rrd)).stream()]
    metric = [c for c in chunks if c.startswith("/sweep/metrics/")]
    assert max(metric.count(c) for c in set(metric)) <= 2
    # no empty view (no paths panel without time series), every table renders
    views = blueprint(rrd)
    assert not any(e.startswith("/sweep/initial/paths") for e in data)
    for v in views.values():
        assert any(e == v["origin"] or e.startswith(v["origin"].rstrip("/") + "/") for e in data), v
    assert {v["origin"] for v in views.values()} >= {"/sweep/initial", "/sweep/settling", "/", "/docs/run"}
    # a colour per series, none near another (they were two near-identical light blues)
    colours = [data[e]["SeriesPoints:colors"][-1][1][0] >> 8 for e in data if e.startswith("/sweep/metrics/energy/")]
    rgb = np.array([((c >> 16) & 255, (c >> 8) & 255, c & 255) for c in colours], dtype=float)
    assert len(rgb) == 2 and np.linalg.norm(rgb[0] - rgb[1]) > 80
    # the bands count their runs: "never settled (n)", "failed (n)"
    bands = dict((t.rsplit(" (", 1)[0], int(t.rsplit("(", 1)[1].rstrip(")"))) for _, t in
                 labels_at(data, "/sweep/settling/axes/band_labels"))
    assert bands == {"never settled": sum(r["status"] == "ok" and r["settling_time"] is None for r in rows),
                     "failed": sum(r["status"] != "ok" for r in rows)}
    summary = data["/docs/sweep"]["TextDocument:text"][-1][1][0].splitlines()
    for i, line in enumerate(summary[:-1]):
        if line.startswith("|") and summary[i + 1].startswith("|---"):
            assert md_cells(line) == md_cells(summary[i + 1])
    assert any(line.startswith("| (1, 1, 0.4636)") for line in summary)  # counts per pose


def test_sweep_paths_of_runs_with_time_series(tmp_path):
    rrd, rows = run_sweep(tmp_path, extra="timeseries: true\n")
    data = read(rrd)
    paths = [e for e in data if e.startswith("/sweep/initial/paths/")]
    assert len(paths) == len(rows) == 6
    drawn = {tuple(p) for p in data["/sweep/initial/poses"]["Arrows2D:origins"][-1][1]}
    for e in paths:  # each path starts at its run's initial pose, in the chart's coordinates
        start = tuple(data[e]["LineStrips2D:strips"][-1][1][0][0])
        assert min(np.hypot(start[0] - p[0], start[1] - p[1]) for p in drawn) < 1.0


GAP_LADDER = """name: mixed
rungs:
  - {name: ideal_chained, plant: ideal, set: {ideal.model: chained}, requires: chained}
  - {name: ideal_unicycle, plant: ideal, set: {ideal.model: unicycle}}
  - {name: only_unicycle, plant: ideal, requires: unicycle}
  - {name: mujoco_clean, plant: mujoco, set: {mujoco.torque_limit: 1.0e+4}}
  - {name: torque_limit, plant: mujoco, reset: [mujoco.torque_limit]}
"""


def test_gap_recording_overlays_every_rung(tmp_path, capsys):
    # ftctrl gap --rerun: one robot per rung that ran (the skipped one has none), each in a colour
    # of its own and labelled with its name, the ideal-model rungs translucent; the time series
    # overlay the rungs, one panel per column (series/<group>/<column>/<rung>), a tab per group
    (tmp_path / "l.yaml").write_text(GAP_LADDER)
    rrd = tmp_path / "g.rrd"
    assert cli.main(["gap", "physics_case1_anftsmc", "--set", "duration=2.0", "--set", "control_dt=1.0e-3", "--ladder",
                     str(tmp_path / "l.yaml"), "--out", str(tmp_path / "o"), "--rerun", f"save:{rrd}", "--quiet"]) == 0
    assert f"wrote rerun recording {rrd}" in capsys.readouterr().out
    data = read(rrd)
    ran = ["ideal_chained", "ideal_unicycle", "mujoco_clean", "torque_limit"]
    robots = sorted(e.split("/")[2] for e in data if re.fullmatch(r"/world/[^/]+/robot", e))
    assert robots == sorted(ran)
    colours = {}
    for rung in ran:
        chassis = data[f"/world/{rung}/robot/chassis"]
        assert chassis["Boxes3D:labels"][-1][1] == [rung]
        rgba = chassis["Boxes3D:colors"][-1][1][0]
        colours[rung] = rgba >> 8  # 0xRRGGBBAA
        assert ((rgba & 0xFF) < 255) == rung.startswith("ideal")  # the ideal-model rungs are ghosts
        assert f"/world/{rung}/path" in data
        for col in ("x", "y", "theta", "u0", "u1"):
            group = "inputs" if col.startswith("u") else "states"
            t, v = series(data, f"/series/{group}/{col}/{rung}")
            assert len(t) == v.size == 2000  # one column per panel
            line = data[f"/series/{group}/{col}/{rung}"]
            assert series_names(data, f"/series/{group}/{col}/{rung}") == [rung]
            assert line["SeriesLines:colors"][-1][1][0] >> 8 == colours[rung]  # the rung's colour in every panel
    assert len(set(colours.values())) == len(ran)
    views = {v["origin"]: v for v in blueprint(rrd).values()}
    assert {"/series/states/x", "/series/states/y", "/series/states/theta", "/series/inputs/u0", "/world"} <= set(views)
    assert not any(o.startswith("/series/") and o.count("/") != 3 for o in views)  # no panel of a whole group
    assert views["/series/states/x"]["legend"] == 2 and "legend" in views["/series/states/y"]
    text = data["/docs/metrics"]["TextDocument:text"][-1][1][0]
    assert all(f"| {rung} |" in text for rung in ran)  # the run table names the rungs


def test_recording_package_is_small_modules_without_an_import_loop():
    # ftctrl/recording/: no module over 500 lines, no function over 80, and the modules' imports
    # of one another form no cycle (none imports the package itself, which exports the light ones)
    import ast
    import graphlib
    from pathlib import Path

    import ftctrl.recording as pkg

    root = Path(pkg.__file__).parent
    graph = {}
    for f in root.glob("*.py"):
        tree = ast.parse(f.read_text())
        assert len(f.read_text().splitlines()) <= 500, f.name
        for n in ast.walk(tree):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert n.end_lineno - n.lineno + 1 <= 80, f"{f.name}: {n.name}"
            assert not (isinstance(n, ast.FunctionDef) and n.name == "__getattr__" and n.col_offset == 0), f.name
        deps = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom) and n.level == 1:
                deps |= {n.module} if n.module else {a.name for a in n.names}
            if isinstance(n, ast.ImportFrom) and n.module == "ftctrl.recording":
                deps.add("__init__")
        if f.stem != "__init__":
            assert "__init__" not in deps and None not in deps, f.name
        graph[f.stem] = deps - {f.stem}
    assert set(graph) >= {"sinks", "style", "scene", "layout", "run", "plot2d", "charts", "sweep", "session"}
    order = list(graphlib.TopologicalSorter(graph).static_order())  # raises CycleError on a loop
    assert order.index("sinks") < order.index("run") and order.index("session") < order.index("__init__")
    assert graph["__init__"] == {"session", "sinks", "style"}  # none of the modules that import rerun


def test_a_command_without_rerun_never_imports_rerun(tmp_path):
    # --rerun off (the default): the session yields an Off recorder and the recorder's modules,
    # which import rerun, are never loaded; with --rerun save they are, and the file is written
    import subprocess
    import sys

    code = ("import sys; from ftctrl.cli import main; rc = main(sys.argv[1:]); "
            "print('RERUN' if 'rerun' in sys.modules else 'NO-RERUN', rc)")
    for extra, want in (([], "NO-RERUN 0"), (["--rerun", "save"], "RERUN 0")):
        out = tmp_path / ("o" + "".join(extra).replace("-", ""))
        res = subprocess.run([sys.executable, "-c", code, "run", "minimal", "--set", "duration=0.2", "--out", str(out), *extra],
                             capture_output=True, text=True)
        assert res.stdout.strip().splitlines()[-1] == want, res.stdout + res.stderr
        assert (out / "recording.rrd").exists() == bool(extra)


def test_session_checks_the_mode_first_and_closes_the_sink_on_an_error(tmp_path):
    # session(): a bad mode is one ConfigError naming --rerun, before a recorder exists; an error
    # inside the body closes the file, which stays readable (everything logged so far is in it)
    from ftctrl import outputs, scenario
    from ftctrl.config import ConfigError
    from ftctrl.recording import session
    from ftctrl.recording.run import Recorder
    from ftctrl.resources import resolve_scenario

    scn = scenario.load(resolve_scenario("minimal"), ["duration=0.2"])
    od = outputs.claim(tmp_path / "o", "run", names=["summary.json"])
    made = []
    with pytest.raises(ConfigError, match="--rerun"), od, session("sav:x", od, False, made.append, "recording.rrd"):
        pass
    assert made == []
    od = outputs.claim(tmp_path / "o2", "run", names=["summary.json"])
    with pytest.raises(RuntimeError, match="boom"), od, session(
        "save", od, False, lambda m: Recorder(m, od.path, scn, ["ideal"], max_rate=0.0), "recording.rrd"
    ) as rec:
        assert rec.rel == "recording.rrd"
        rec.observer("ideal")({"t": np.arange(5) * 0.04, "x": np.ones(5), "y": np.zeros(5), "theta": np.zeros(5)})
        rec._flush("ideal")
        raise RuntimeError("boom")
    data = read(tmp_path / "o2" / "recording.rrd")
    assert len(series(data, "/series/states/ideal")[0]) == 5


def test_readme_quotes_the_rerun_cost_results():
    # README's sentence on rerun's cost quotes benchmarks/results/rerun_cost.json (benchmarks/rerun_cost.py):
    # the CPU and wall ratios at 1 kHz, every row's CPU ratio, and "less than a tenth" only while the
    # 1 kHz ratios are below 0.1
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    rows = {r["case"]: r for r in json.loads((root / "benchmarks" / "results" / "rerun_cost.json").read_text())["rows"]}
    text = " ".join((root / "README.md").read_text().split())
    m = re.search(r"Logging a 12 s run at 1 kHz \(the default\) costs (.*?)rerun_cost\.json", text)
    assert m, "README's sentence on rerun's cost"
    ideal, both, every = (rows[c] for c in ("ideal, dt 1e-4, logged at 1 kHz", "both plants, dt 1e-3, every row",
                                            "ideal, dt 1e-4, every row logged"))
    quoted = [float(x) for x in re.findall(r"(?<![\d.e-])(0\.\d+)", m.group(1))]
    expect = [ideal["CPU logging / run"], both["CPU logging / run"], ideal["median pair ratio"], both["median pair ratio"],
              every["CPU logging / run"]]
    assert quoted == [float(f"{x:.2g}") for x in expect], (quoted, expect)
    below = all(r[k] < 0.1 for r in (ideal, both) for k in ("CPU logging / run", "median pair ratio"))
    assert m.group(1).startswith("less than a tenth") == below
