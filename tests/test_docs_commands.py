"""The documentation is executed: every command it shows is registered with its expected exit code
(tests/docs_commands.py); .ci/docs_check runs them (here: that docs and registry agree, and the runner)."""

import re
import textwrap

from docs_commands import REGISTRY, ROOT, Shown, check, example_files, parse, shown, split_comment

SHOWN = shown()


def test_parse_finds_shell_lines_indented_blocks_and_listed_commands():
    md = textwrap.dedent("""\
        Intro `ftctrl run` in prose is a name, not a command.

        ```bash
        # a comment line
        ftctrl run a   # note: exit 1
        FOO=1 ftctrl run \\
          b --set x="#1"
        ```

        ```python
        ftctrl = 1
        ```

        ```yaml
        # x.yaml
        name: x
        ```

        Run

            python benchmarks/x.py

        | script | command |
        |---|---|
        | `x.py` | `.venv/bin/python benchmarks/x.py [--workers 2]` (add `--quick`) |

        Command: `python benchmarks/y.py --workers 1`; and `ftctrl.loop.simulate(c)` is Python.
        """)
    assert parse(md, "f.md") == [
        Shown("ftctrl run a", "f.md", 5, "note: exit 1"),
        Shown('FOO=1 ftctrl run b --set x="#1"', "f.md", 6),
        Shown("python benchmarks/x.py", "f.md", 21),
        Shown(".venv/bin/python benchmarks/x.py [--workers 2]", "f.md", 25),
        Shown("python benchmarks/y.py --workers 1", "f.md", 27),
    ]
    assert split_comment("a 'b # c' # d") == ("a 'b # c'", "d")


def test_every_documented_command_is_registered():
    assert SHOWN, "no commands found in the docs"
    missing = sorted({f"{c.file}:{c.line}: {c.text}" for c in SHOWN if c.text not in REGISTRY})
    assert missing == [], "add these to tests/docs_commands.py REGISTRY"


def test_the_registry_holds_no_command_the_docs_no_longer_show():
    assert sorted(set(REGISTRY) - {c.text for c in SHOWN}) == []


def test_the_main_examples_are_found():
    texts = {c.text for c in SHOWN}
    assert "ftctrl run paper_case2_anftsmc --plant both" in texts
    assert "ftctrl report paper --out results/paper" in texts
    assert any(t.startswith("python3 -m venv .venv") and t.endswith("ftctrl run paper_case1_anftsmc") for t in texts)
    assert ".venv/bin/python benchmarks/model_checks.py" in texts  # MEASUREMENTS.md's indented block


def test_entries_are_complete():
    for cmd, d in REGISTRY.items():
        assert d.tier in ("fast", "slow", "ci", "not run"), cmd
        if d.tier == "not run":
            assert d.exit is None and len(d.why) > 20, cmd
        else:
            assert d.exit in (0, 1), cmd
            assert d.exit == 0 or d.why, f"{cmd}: a failed run is documented with its reason"
            assert all(a in REGISTRY and REGISTRY[a].tier != "not run" for a in d.after), cmd
            assert set(d.needs) <= {"inputs", "plugin", "package", "examples"}, cmd
    assert [c for c, d in REGISTRY.items() if d.tier == "ci"] == [
        'python3 -m venv .venv && .venv/bin/pip install -e ".[test]" && .venv/bin/ftctrl run paper_case1_anftsmc']


def test_a_failed_run_is_said_next_to_its_command():
    """Where a documented command ends in a failed run (exit 1), its line says so; no line says
    an exit code the registry does not expect."""
    for c in (c for c in SHOWN if c.text in REGISTRY):
        d = REGISTRY[c.text]
        said = {int(n) for n in re.findall(r"\bexit (\d+)", c.comment)}
        if d.exit == 1:
            assert 1 in said, f"{c.file}:{c.line}: {c.text} exits 1; say so in its comment"
        assert said <= {d.exit}, f"{c.file}:{c.line}: comment says exit {said}, registry {d.exit}"


def test_the_readme_says_why_the_physics_examples_fail():
    readme = " ".join((ROOT / "README.md").read_text().split())
    for time_s in ("t = 9.45 s", "t = 3.45 s", "t = 1.07 s"):
        assert time_s in readme
    assert "53 of the 1,000 runs" in readme and "154 of the 200 runs" in readme


def test_the_readme_gives_the_files_its_plugin_commands_name():
    files = example_files()
    assert {"my_controller.py", "p.yaml", "s.yaml"} <= set(files)
    assert "class Proportional(Controller)" in files["my_controller.py"]
    assert "base: p.yaml" in files["s.yaml"]


def test_ci_runs_every_documented_command():
    run = (ROOT / ".ci" / "run").read_text()
    check_script = ROOT / ".ci" / "docs_check"
    # each step is "step NAME COMMAND" (the step's wall time is printed as it ends)
    steps = [re.sub(r"^step \S+ ", "", line.split("#")[0].strip()) for line in run.splitlines() if not line.startswith("#")]
    assert "python -m pytest -q" in steps and ".ci/docs_check" in steps
    assert steps.index("python -m pytest -q") < steps.index(".ci/docs_check")
    assert "tests/docs_commands.py all" in check_script.read_text()
    assert check_script.stat().st_mode & 0o111


def test_chains_keep_readers_with_their_inputs_and_viewers_apart_from_each_other():
    """.ci/docs_check runs chains side by side: each command is in exactly one chain, after every
    command whose results it reads (``after``), and every command that talks to a viewer or binds a
    fixed port is in one chain (two at once would take the same port)."""
    from docs_commands import chains

    todo = [c for c, d in REGISTRY.items() if d.tier in ("fast", "slow")]
    groups = chains(todo)
    assert sorted(c for g in groups for c in g) == sorted(todo) and len(groups) > 10
    where = {c: i for i, g in enumerate(groups) for c in g}
    for c in todo:
        for a in REGISTRY[c].after:
            assert where[a] == where[c] and groups[where[c]].index(a) < groups[where[c]].index(c), (c, a)
    viewers = {where[c] for c in todo if re.search(r"--rerun (spawn|connect|serve)", c)}
    assert len(viewers) == 1


def test_a_command_past_its_limit_is_stopped_and_reported_in_one_line(tmp_path, monkeypatch):
    """The limit is LIMIT_S times this machine's calibrated slowness (>= 1); past it the command's
    whole process group is killed and the report is one TIMEOUT line naming it, never a traceback."""
    import docs_commands

    assert docs_commands.slowness() >= 1.0 and docs_commands.limit_s() == docs_commands.LIMIT_S * docs_commands.slowness()
    command = "echo started; sleep 60"
    monkeypatch.setitem(REGISTRY, command, docs_commands.Doc("slow", 0))
    monkeypatch.setattr(docs_commands, "LIMIT_S", 0.5 / docs_commands.slowness())
    (r,) = check(command, tmp_path)
    assert r.rc is None and r.wall_s < 10 and r.output == "started\n"
    text = docs_commands.report([r])
    first = text.splitlines()[0]
    assert first.startswith(f"TIMEOUT {command}: timed out after ") and "slowness" in first
    assert "Traceback" not in text
