"""Written by ftctrl tune: a plug-in that adds the study's best gains as the preset
``anftsmc/bench_tuned`` (physics with 6 gains replaced).

Study: 8 complete trials, 0 pruned, suite default
(dev split), tasks robot_clean, robot_body_disturbance; best trial 7, dev score 0.156017.
Use: ``ftctrl bench run anftsmc/bench_tuned --plugin best_preset.py [--split test --salt-file FILE]``.
"""

import dataclasses

from ftctrl import controllers
from ftctrl.controllers import RobotScaled

NAME, BASE, PRESET = 'anftsmc', 'physics', 'bench_tuned'
GAINS = {
    'T1': 8.55151020449742,
    'h1': 4.163597226075319,
    'h2': 0.055087349761003664,
    'a': 1.5821899961194195,
    'K2': 4.786800508662936,
    'boundary_layer': 0.07133407671882765,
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
