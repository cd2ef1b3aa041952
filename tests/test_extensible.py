"""A user-written controller and disturbance term, registered and run through the CLI."""

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from ftctrl import cli, controllers
from ftctrl.config import param
from ftctrl.disturbances import Term, register_term, term_types, unregister_term

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture
def readme_controller():
    """Execute the README's 'Adding a controller' example exactly as printed."""
    text = README.read_text()
    section = text.split("## Adding a controller", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own README
    yield namespace["Proportional"]
    controllers.unregister("proportional")


def test_readme_controller_runs_through_the_cli(readme_controller, tmp_path, capsys):
    assert "proportional" in controllers.names()
    scn = tmp_path / "p.yaml"
    scn.write_text(
        "name: p\nduration: 2.0\ncontrol_dt: 1.0e-3\n"
        "initial: {x: 1.0, y: 0.0, theta: 0.0}\n"
        "controller: {name: proportional, gains: {k0: 3.0}}\n"
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(scn), "--out", str(out)]) == 0
    run = json.loads((out / "summary.json").read_text())["runs"][0]
    assert run["controller"] == "proportional"
    assert "sigma_reaching_time" not in run["metrics"]  # no sigma signal declared
    # z0' = -3 z0 from z0 = 1 under a 1 ms hold: z0(2) = (1 - 3e-3)^2000 (exact for the held law)
    assert run["final"]["x"] == pytest.approx((1 - 3e-3) ** 2000, rel=1e-9)
    # a gain the class does not have is refused with the key named
    scn.write_text(scn.read_text().replace("k0: 3.0", "k9: 3.0"))
    assert cli.main(["run", str(scn), "--out", str(tmp_path / "o2")]) == 2
    assert "controller.gains.k9: unknown key" in capsys.readouterr().err


@dataclass(frozen=True)
class Chirp(Term):
    """d(t) = amplitude * sin(rate * t^2)."""

    type: ClassVar[str] = "chirp_test"
    amplitude: float = param(1.0, "amplitude")
    rate: float = param(1.0, "rate [rad/s^2]")

    def __call__(self, t):
        return self.amplitude * np.sin(self.rate * np.asarray(t, dtype=float) ** 2)

    def bound(self):
        return abs(self.amplitude)


def test_user_disturbance_term_runs_through_the_cli(tmp_path):
    register_term(Chirp)
    try:
        scn = tmp_path / "c.yaml"
        scn.write_text(
            "name: c\nduration: 1.0\ncontrol_dt: 1.0e-3\n"
            "initial: {x: 0.0, y: 0.0, theta: 0.0}\n"
            "controller: {name: anftsmc}\n"
            "disturbance: {D1: [{type: chirp_test, amplitude: 0.25, rate: 3.0}]}\n"
        )
        out = tmp_path / "out"
        assert cli.main(["run", str(scn), "--out", str(out)]) == 0
        import pyarrow.parquet as pq

        tab = pq.read_table(out / "ideal" / "timeseries.parquet")
        t = tab.column("t").to_numpy()
        np.testing.assert_allclose(tab.column("D1").to_numpy(), 0.25 * np.sin(3.0 * t**2), atol=1e-15)
        assert float(np.max(np.abs(tab.column("D0").to_numpy()))) == 0.0
    finally:
        unregister_term("chirp_test")
    assert "chirp_test" not in term_types()
