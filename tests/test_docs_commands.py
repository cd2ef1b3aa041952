"""The documentation is executed: every command it shows is registered with its expected exit code
(tests/docs_commands.py), the fast ones run here, the slow ones in .ci/docs_check."""

import re
import textwrap

import pytest
from docs_commands import REGISTRY, ROOT, Shown, check, example_files, parse, shown, split_comment

SHOWN = shown()


def _shares_with(command: str) -> str:
    """The fast command whose directory ``command``'s test runs in: its first ``after`` command if it
    has one, itself if another fast command reads its results, else ''."""
    after = REGISTRY[command].after
    if after:
        return after[0]
    return command if any(command in d.after for c, d in REGISTRY.items() if d.tier == "fast") else ""


# a command and those reading its results go to one xdist worker, in registry order
FAST = [pytest.param(c, marks=pytest.mark.xdist_group(f"docs: {_shares_with(c)}")) if _shares_with(c) else c
        for c, d in REGISTRY.items() if d.tier == "fast"]
_RAN: dict[str, object] = {}  # fast command -> the directory its test ran it in, once it passed there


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


def test_ci_runs_the_slow_tier():
    run = (ROOT / ".ci" / "run").read_text()
    check_script = ROOT / ".ci" / "docs_check"
    # each step is "step NAME COMMAND" (the step's wall time is printed as it ends)
    steps = [re.sub(r"^step \S+ ", "", line.split("#")[0].strip()) for line in run.splitlines() if not line.startswith("#")]
    assert "python -m pytest -q" in steps and ".ci/docs_check" in steps
    assert steps.index("python -m pytest -q") < steps.index(".ci/docs_check")
    assert "tests/docs_commands.py slow" in check_script.read_text()
    assert check_script.stat().st_mode & 0o111


@pytest.mark.parametrize("command", FAST)
def test_fast_documented_command(command, tmp_path):
    """Runs exactly as shown, in a fresh directory: exit code, output and files as registered. A
    command that reads the results of others (``after``) runs in the directory where their own tests
    ran them, as a user following the docs (and .ci/docs_check) does; run alone, it runs them first."""
    after = REGISTRY[command].after
    dirs = {_RAN.get(a) for a in after}
    cwd = dirs.pop() if len(dirs) == 1 and None not in dirs else tmp_path
    results = check(command, cwd, already=after if cwd != tmp_path else ())
    bad = [f"{r.command}: {'; '.join(r.problems)}\n{r.output[-2000:]}" for r in results if r.problems]
    assert bad == []
    _RAN[command] = cwd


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
