"""Test helpers shared by several test modules."""

from ftctrl.controllers.base import Controller


class ConstantInput(Controller):
    """Constant chained inputs ``(u0, u1)``: an open-loop test controller."""

    name = "const_test"
    Gains = dict
    presets = {"paper": {}}

    def __init__(self, u0, u1):
        self.gains = {}
        self.u = (u0, u1)

    def law(self, t, z0, z1, z2, memory, dt, ops):
        return self.u[0], self.u[1], memory, ()
