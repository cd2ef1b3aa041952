"""ftctrl: a physics-based benchmark for fixed-time stabilization of nonholonomic robots.

Layers (imports point one way, downwards):

- ``mathops``, ``config``: element-wise math backends; strict typed configs.
- ``controllers``: pure control laws (t, chained state) -> (u0, u1); never see a plant.
- ``disturbances``: D0(t), D1(t) as open-loop time signals.
- ``plants``: the ideal kinematic plants (and, later, MuJoCo).
- ``loop``: the sampled-data loop that drives any plant with any controller.
- ``theory``, ``metrics``: settling-time bounds and run metrics.
- ``scenario``, ``runner``, ``results``, ``report``, ``cli``: assembly and output.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("ftctrl")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+local"
