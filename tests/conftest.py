import math

import pytest

from ftctrl import scenario

MINIMAL = {
    "name": "t",
    "plant": "ideal",
    "duration": 0.5,
    "control_dt": 1.0e-3,
    "initial": {"x": 1.0, "y": 1.0, "theta": math.atan(0.5)},
    "controller": {"name": "anftsmc", "preset": "paper"},
    "disturbance": {"preset": "case1"},
}


@pytest.fixture
def minimal_data():
    import copy

    return copy.deepcopy(MINIMAL)


@pytest.fixture
def short_scenario(minimal_data):
    return scenario.from_data(minimal_data)


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """The output directory of one ``ftctrl report paper --quick`` (REPORT.md, report.json, figures/,
    runs/, sensitivity/), run once per test session (the quick report is the suite's most expensive
    command: about 1-2 min) and shared by every test that reads it. Tests only read it."""
    from ftctrl import cli

    out = tmp_path_factory.mktemp("quick_report")
    assert cli.main(["report", "paper", "--quick", "--out", str(out)]) == 0
    return out


def _shared_fixture(item) -> str | None:
    """The first fixture of ``item``'s own (tests/) with module or session scope, or None: the tests
    that read one such fixture run on one xdist worker, so that it is computed once per session, not
    once per worker that happens to get one of its tests."""
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    for name in getattr(item, "fixturenames", ()):
        for fd in defs.get(name, ()):
            if fd.scope in ("module", "session") and "/tests/" in str(getattr(fd.func, "__code__", None).co_filename):
                return f"{fd.baseid or 'conftest'}::{name}"
    return None


def pytest_collection_modifyitems(config, items):
    """The tests that read :func:`quick_report` go first, as one xdist group (pyproject.toml runs the
    suite on 2 workers, ``--dist loadgroup``): one worker runs the report, the suite's longest item,
    from the start, and the tests that read it, while the other runs the rest. The readers of every
    other shared fixture (module or session scope, e.g. test_tune's study) are a group each too."""
    first = [item for item in items if "quick_report" in getattr(item, "fixturenames", ())]
    for item in first:
        item.add_marker(pytest.mark.xdist_group("quick_report"))
    for item in items:
        if item not in first and (group := _shared_fixture(item)) is not None:
            item.add_marker(pytest.mark.xdist_group(group))
    items[:] = first + [item for item in items if item not in first]
