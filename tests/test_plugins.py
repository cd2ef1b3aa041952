"""Plugins through the CLI: --plugin FILE.py / MODULE, the ftctrl.plugins entry points, sweep workers."""

import hashlib
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from ftctrl import cli, controllers, plants, plugins
from ftctrl.disturbances import terms

README = Path(__file__).resolve().parents[1] / "README.md"
ROOT = README.parent

SCENARIO = (
    "name: p\nduration: 0.3\ncontrol_dt: 1.0e-3\n"
    "initial: {x: 1.0, y: 0.0, theta: 0.0}\n"
    "controller: {name: proportional, gains: {k0: 3.0}}\n"
)
SWEEP = """\
name: psweep
base: p.yaml
batch: 2
axes:
  - grid: {controller.gains.k0: [1.0, 3.0]}
  - list: [{initial.x: 1.0, initial.y: 0.5}, {initial.x: -2.0, initial.y: 1.0}]
"""


def readme_code() -> str:
    """The README's 'Adding a controller' example, as printed."""
    section = README.read_text().split("## Adding a controller", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.fixture(autouse=True)
def isolated(monkeypatch):
    """Plugins loaded in-process by a test do not leak into the registry of the other tests."""
    monkeypatch.setattr(controllers.registry, "_REGISTRY", controllers.registry._REGISTRY.copy())
    monkeypatch.setattr(terms, "_TERMS", terms._TERMS.copy())
    for name in plants.names():  # the built-ins registered first: registered in the copy, they would go with it
        plants.get(name)
    monkeypatch.setattr(plants, "_REGISTRY", plants._REGISTRY.copy())
    monkeypatch.setattr(plugins, "_loaded", {})
    monkeypatch.setattr(plugins, "_info", {}, raising=False)
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.startswith(("ftctrl_plugin_", "ftctrl_test_")):
            del sys.modules[name]


@pytest.fixture
def project(tmp_path):
    """tmp_path with the README controller as p.py, a scenario p.yaml using it and a sweep s.yaml of it."""
    (tmp_path / "p.py").write_text(readme_code())
    (tmp_path / "p.yaml").write_text(SCENARIO)
    (tmp_path / "s.yaml").write_text(SWEEP)
    return tmp_path


def ftctrl(*args, cwd, env=None, prelude=""):
    """``python -c '<prelude>; ftctrl.cli.main(args)'`` in a fresh process."""
    code = f"import sys\n{prelude}\nfrom ftctrl.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    full_env = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=300)


def table(path):
    return sorted(pq.read_table(path).to_pylist(), key=lambda r: (r["index"], r["plant"]))


def test_readme_controller_from_a_file(project, monkeypatch, capsys):
    monkeypatch.chdir(project)
    assert "proportional" not in controllers.names()
    assert cli.main(["run", "p.yaml", "--out", "o0"]) == 2  # nothing imports the user's module
    assert "controller.name" in capsys.readouterr().err
    assert cli.main(["run", "--plugin", "p.py", "p.yaml", "--out", "o"]) == 0
    run = json.loads((project / "o" / "summary.json").read_text())["runs"][0]
    assert run["controller"] == "proportional"
    assert run["final"]["x"] == pytest.approx((1 - 3e-3) ** 300, rel=1e-9)  # z0' = -3 z0, held 1 ms
    capsys.readouterr()
    assert cli.main(["validate", "--plugin", "p.py", "p.yaml"]) == 0
    assert "controller proportional/paper" in capsys.readouterr().out
    assert cli.main(["list", "--plugin", "p.py"]) == 0
    assert re.search(r"^\s+proportional\s+presets: paper$", capsys.readouterr().out, re.M)
    assert cli.main(["keys", "--plugin", "p.py"]) == 0
    keys = capsys.readouterr().out
    assert "controller.gains for proportional" in keys and re.search(r"^k0 .* gain on z0", keys, re.M)


def test_loading_a_plugin_twice_imports_it_once(project, monkeypatch):
    monkeypatch.chdir(project)
    (project / "p.py").write_text(readme_code() + "\nimport pathlib\nwith open('imports.log', 'a') as f:\n    f.write('x')\n")
    args = ["validate", "--plugin", "p.py", "--plugin", "./p.py", "--plugin", str(project / "p.py"), "p.yaml"]
    assert cli.main(args) == 0
    assert cli.main(args) == 0
    assert (project / "imports.log").read_text() == "x"


def test_module_name_on_pythonpath(project, tmp_path_factory):
    plug = tmp_path_factory.mktemp("plug")
    (plug / "ftctrl_test_myctrl.py").write_text(readme_code())
    elsewhere = tmp_path_factory.mktemp("cwd")
    env = {"PYTHONPATH": os.pathsep.join([str(plug), str(ROOT)])}
    r = ftctrl("run", "--plugin", "ftctrl_test_myctrl", project / "p.yaml", "--out", "o", cwd=elsewhere, env=env)
    assert r.returncode == 0, r.stderr
    assert json.loads((elsewhere / "o" / "summary.json").read_text())["runs"][0]["controller"] == "proportional"


def test_sweep_on_spawned_workers_equals_one_worker(project, monkeypatch):
    monkeypatch.chdir(project)
    assert cli.main(["sweep", "--plugin", "p.py", "s.yaml", "--out", "one"]) == 0
    # spawned workers share nothing with the parent: they must import the plugin themselves
    spawn = "import multiprocessing; multiprocessing.set_start_method('spawn')"
    r = ftctrl("sweep", "--plugin", "p.py", "s.yaml", "--workers", "2", "--out", "two", cwd=project,
               env={"PYTHONPATH": str(ROOT)}, prelude=spawn)
    assert r.returncode == 0, r.stderr
    one, two = table(project / "one" / "results.parquet"), table(project / "two" / "results.parquet")
    assert len(one) == 4 and all(row["status"] == "ok" for row in one)
    assert len({row["final.x"] for row in one}) == 4  # the gains and initial poses reached the runs
    assert two == one


def test_sweep_on_dask_equals_local(project, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.chdir(project)
    assert cli.main(["sweep", "--plugin", "p.py", "s.yaml", "--out", "local"]) == 0
    assert cli.main(["sweep", "--plugin", "p.py", "s.yaml", "--executor", "dask", "--workers", "2", "--out", "dask"]) == 0
    local = table(project / "local" / "results.parquet")
    assert len(local) == 4 and all(row["status"] == "ok" for row in local)
    assert table(project / "dask" / "results.parquet") == local


BROKEN = {
    "syntax_error": ("bad.py", "def f(:\n", "failed to import (SyntaxError: "),
    "raises": ("bad.py", "x = undefined_name\n", "failed to import (NameError: name 'undefined_name' is not defined)"),
    "import_error": ("bad.py", "import ftctrl_no_such_module\n", "failed to import (ModuleNotFoundError: No module named"),
    "missing_file": ("missing.py", None, "no such file"),
    "missing_module": ("ftctrl_no_such_module", None, "failed to import (ModuleNotFoundError: No module named"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
@pytest.mark.parametrize("command", ["run", "sweep"])
def test_broken_plugin_is_one_line(case, command, project, monkeypatch, capsys):
    spec, text, expect = BROKEN[case]
    monkeypatch.chdir(project)
    if text is not None:
        (project / spec).write_text(text)
    target = "p.yaml" if command == "run" else "s.yaml"
    assert cli.main([command, "--plugin", "p.py", "--plugin", spec, target, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: --plugin {spec}: ") and expect in err[0], err
    assert not (project / "out").exists()


def write_dist(site: Path, module: str, code: str, ep_name: str = "mine") -> None:
    """A minimal installed distribution: the module and a dist-info declaring it as an ftctrl.plugins entry point."""
    (site / f"{module}.py").write_text(code)
    info = site / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[ftctrl.plugins]\n{ep_name} = {module}\n")


def test_entry_point_loads_without_plugin_flag(project, tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    write_dist(site, "ftctrl_test_ep", readme_code())
    env = {"PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}
    r = ftctrl("run", "p.yaml", "--out", "o", cwd=project, env=env)
    assert r.returncode == 0, r.stderr
    summary = json.loads((project / "o" / "summary.json").read_text())
    assert summary["runs"][0]["controller"] == "proportional"
    module = site / "ftctrl_test_ep.py"
    assert summary["plugins"] == [{"source": "entry point", "entry_point": "mine = ftctrl_test_ep",
                                   "distribution": "ftctrl_test_ep 0.1", "module": "ftctrl_test_ep",
                                   "file": str(module.resolve()), "sha256": sha256(module)}]


BROKEN_EP = ("error: entry point mine = ftctrl_test_broken (ftctrl.plugins, distribution ftctrl_test_broken 0.1): "
             "failed to import (RuntimeError: boom)")


@pytest.fixture
def broken_site(tmp_path_factory):
    """A site directory with a broken entry point and a working one (the README controller)."""
    site = tmp_path_factory.mktemp("site")
    write_dist(site, "ftctrl_test_broken", textwrap.dedent("raise RuntimeError('boom')\n"))
    write_dist(site, "ftctrl_test_good", readme_code(), ep_name="good")
    return {"PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}


def test_broken_entry_point_stops_a_command_in_one_line(project, broken_site):
    r = ftctrl("run", "p.yaml", "--out", "o", cwd=project, env=broken_site)
    assert r.returncode == 2 and r.stdout == ""
    err = r.stderr.strip().splitlines()
    assert err == [BROKEN_EP], err
    assert not (project / "o").exists()


def test_list_and_version_skip_a_broken_entry_point_with_one_line(project, broken_site):
    r = ftctrl("list", cwd=project, env=broken_site)
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip().splitlines() == ["warning: " + BROKEN_EP.removeprefix("error: ") + " (skipped)"]
    assert re.search(r"^\s+proportional\s+presets: paper$", r.stdout, re.M)  # the working entry point's controller
    assert re.search(r"^\s+anftsmc\s+presets:", r.stdout, re.M)
    r = ftctrl("--version", cwd=project, env=broken_site)
    assert r.returncode == 0 and re.fullmatch(r"ftctrl \S+\n", r.stdout), (r.stdout, r.stderr)
    assert r.stderr.strip().splitlines() == ["warning: " + BROKEN_EP.removeprefix("error: ") + " (skipped)"]


CLASH = {  # what the plugin registers, the name that clashes, the line's ending
    "controller": ("from ftctrl import controllers\nfrom ftctrl.controllers.anftsmc import ANFTSMC\n\n"
                   "@controllers.register{how}\nclass Mine(ANFTSMC):\n    pass\n",
                   "registers controller 'anftsmc', which ftctrl.controllers.anftsmc already registered "
                   "(to override it, say so: @controllers.register(replace=True))"),
    "term": ("from ftctrl import disturbances\nfrom ftctrl.disturbances import Sin\n\n"
             "@disturbances.register_term{how}\nclass Mine(Sin):\n    pass\n",
             "registers disturbance term 'sin', which ftctrl.disturbances.terms already registered "
             "(to override it, say so: @disturbances.register_term(replace=True))"),
    "plant": ("import dataclasses\nfrom ftctrl import plants\n\n"
              "def build(scn, coordinates):\n    raise RuntimeError('not built')\n\n"
              "plants.register(plants.PlantEntry('mujoco', 'mine', build){how})\n",
              "registers plant 'mujoco', which ftctrl.plants.mujoco.entry already registered "
              "(to override it, say so: plants.register(entry, replace=True))"),
}


@pytest.mark.parametrize("kind", sorted(CLASH))
def test_a_name_clash_is_refused_unless_the_plugin_says_it_overrides(kind, project, monkeypatch, capsys):
    code, expect = CLASH[kind]
    monkeypatch.chdir(project)
    (project / "clash.py").write_text(code.format(how=""))
    assert cli.main(["run", "--plugin", "clash.py", "p.yaml", "--out", "out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: --plugin clash.py: {expect}"], err
    assert not (project / "out").exists()
    (project / "override.py").write_text(code.format(how="(replace=True)" if kind != "plant" else ", replace=True"))
    assert cli.main(["validate", "--plugin", "override.py", "minimal", "--plant", "ideal"]) == 0
    registered = {"controller": lambda: controllers.get("anftsmc"), "term": lambda: terms.term_types()["sin"],
                  "plant": lambda: plants.get("mujoco").build}[kind]()
    assert registered.__module__.startswith("ftctrl_plugin_override_")


def test_the_same_class_registered_twice_is_no_clash():
    cls = controllers.get("anftsmc")
    assert controllers.register(cls) is cls and controllers.get("anftsmc") is cls


def sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_summary_sweep_and_gap_record_the_plugins(project, monkeypatch):
    monkeypatch.chdir(project)
    (project / "l.yaml").write_text("name: l\nrungs: [{name: a, plant: ideal}, {name: b, plant: ideal, set: {ideal.model: "
                                    "unicycle}}]\n")
    assert cli.main(["run", "--plugin", "p.py", "p.yaml", "--out", "o"]) == 0
    assert cli.main(["sweep", "--plugin", "p.py", "s.yaml", "--out", "sw"]) == 0
    assert cli.main(["gap", "--plugin", "p.py", "p.yaml", "--ladder", "l.yaml", "--out", "g"]) == 0
    expect = [{"source": "--plugin", "spec": str(project / "p.py"), "file": str(project / "p.py"),
               "sha256": sha256(project / "p.py")}]
    for doc in ("o/summary.json", "sw/sweep.json", "g/gap.json"):
        got = json.loads((project / doc).read_text())["plugins"]
        assert [{k: v for k, v in r.items() if k != "module"} for r in got] == expect, doc
        assert got[0]["module"].startswith("ftctrl_plugin_p_")


def test_a_run_without_plugins_records_none(project, monkeypatch):
    monkeypatch.chdir(project)
    assert cli.main(["run", "minimal", "--set", "duration=0.01", "--out", "o"]) == 0
    assert json.loads((project / "o" / "summary.json").read_text())["plugins"] == []
