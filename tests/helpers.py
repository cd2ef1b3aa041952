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


def rrd_scalars(path, timeline: str):
    """Read a .rrd with rerun's own reader: ``(reader, {entity: (index, values)}, entity paths)``
    for the Scalars logged on ``timeline`` (index as int64: nanoseconds for a duration
    timeline, the sequence number for a sequence one), chunks concatenated in file order."""
    import numpy as np
    import rerun as rr

    reader = rr.chunk.RrdReader(str(path))
    series, paths = {}, set()
    for ch in reader.stream():
        paths.add(ch.entity_path)
        rb = ch.to_record_batch()
        if "Scalars:scalars" in rb.schema.names and timeline in rb.schema.names:
            idx = rb.column(timeline).cast("int64").to_numpy()
            v = np.array([x[0] for x in rb.column("Scalars:scalars").to_pylist()])
            old = series.get(ch.entity_path, (np.zeros(0, dtype=np.int64), np.zeros(0)))
            series[ch.entity_path] = (np.concatenate([old[0], idx]), np.concatenate([old[1], v]))
    return reader, series, paths
