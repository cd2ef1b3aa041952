"""Written by ftctrl tune: a plug-in that adds the study's best gains as the preset
``anftsmc/bench_tuned`` (bench_tuned with 6 gains replaced).

Study: 34 complete trials, 6 pruned, suite default
(dev split), tasks robot_clean, robot_body_disturbance; best trial 33, dev score 0.115591.
Use: ``ftctrl bench run anftsmc/bench_tuned --plugin best_preset.py [--split test --salt-file FILE]``.
"""

import dataclasses

from ftctrl import controllers
from ftctrl.controllers import RobotScaled

NAME, BASE, PRESET = 'anftsmc', 'bench_tuned', 'bench_tuned'
GAINS = {
    'T1': 8.502449734576654,
    'h1': 0.25706974377533376,
    'h2': 0.9911719866258343,
    'a': 1.7543441499620631,
    'K2': 1.049072647293005,
    'boundary_layer': 0.27142332013341386,
}

_cls = controllers.get(NAME)
_base = _cls.presets[BASE]
if isinstance(_base, RobotScaled):  # scaled from the scenario's robot: replace after scaling
    _preset = RobotScaled(lambda e: dataclasses.replace(_base(e), **GAINS), "ftctrl tune: " + BASE + " with GAINS")
else:
    _preset = dataclasses.replace(_base, **GAINS)
if PRESET in _cls.presets and _cls.presets[PRESET] != _preset:
    raise ValueError(f"{NAME} already has a preset {PRESET!r}: choose another --preset-name")
_cls.presets[PRESET] = _preset
