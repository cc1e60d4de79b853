"""Map-sized coordinates: a plan far from the world origin is computed in a frame near its start.

A map's coordinates can be as large as 1e9 m (the TPCAP parking cases sit at x = 4.5e9 m),
where a double resolves only about 1e-6 m and the sum of a large position and a small step
loses the step's low digits at every RK4 stage. A plan whose start lies 500 m or more from the
world origin is therefore computed in a *local frame*: the world translated by an offset, the
start's ``(x, y)`` rounded to the kilometre. The offset is a multiple of 1000, so every
coordinate within a kilometre of it is translated exactly (Sterbenz: the difference of two
doubles within a factor of two is exact). The start, the goal's position, the obstacles and
the map are translated into it; the solver and the dense clearance check work there; the
result (``goal``, ``y_final`` and the states ``q`` of ``trajectory.npz``) is translated back to
the world frame. Controls, the coefficients and every distance are the same in both frames.

A start within 500 m of the origin gives the offset ``(0, 0)``, and the run is computed in the
world frame itself (bit for bit as without this module).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

#: the grid the offset is rounded to [m]
ROUND_TO = 1000.0
#: beyond this [m] a double's spacing exceeds 1e-4 m: no frame helps, the run stays as given
#: (and its own checks refuse what overflows)
FARTHEST = 1e12


@dataclass(frozen=True)
class LocalFrame:
    """A translation of the plane: local = world - ``offset`` (x, y) [m]."""

    offset: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def of(cls, config, system) -> LocalFrame:
        """The frame a run is computed in: the start's ``(x, y)`` rounded to the kilometre, for
        a plan of a system with a mobile base (``q[0:2]`` its position); else the world's."""
        if system.robot.root == "fixed" or not hasattr(config.task, "goal"):
            return cls()
        if not all(abs(v) < FARTHEST for v in config.q0[:2]):
            return cls()
        x0, y0 = (float(round(v / ROUND_TO) * ROUND_TO) for v in config.q0[:2])
        return cls((x0 + 0.0, y0 + 0.0))  # (-0.0 -> 0.0)

    @property
    def identity(self) -> bool:
        """The local frame is the world frame."""
        return self.offset == (0.0, 0.0)

    def shift(self, values, sign: float = -1.0) -> tuple[float, ...]:
        """``values`` with its first two numbers translated (``sign`` -1: world -> local)."""
        out = [float(v) for v in values]
        out[0] += sign * self.offset[0]
        out[1] += sign * self.offset[1]
        return tuple(out)

    def to_local(self, config):
        """The run expressed in the local frame (the same run when the frame is the world's)."""
        if self.identity:
            return config
        task = dataclasses.replace(config.task, goal=self.shift(config.task.goal))
        obstacles = tuple(ob.shifted(self.offset) for ob in config.obstacles)
        return dataclasses.replace(config, q0=self.shift(config.q0), task=task,
                                   obstacles=obstacles, frame_offset=self.offset)  # fmt: skip

    def record_to_world(self, record: dict) -> dict:
        """A plan's ``result.json`` record with ``goal`` and ``y_final`` in the world frame."""
        if self.identity:
            return record
        out = dict(record)
        for key in ("goal", "y_final"):
            if out.get(key) is not None and None not in out[key][:2]:
                out[key] = list(self.shift(out[key], +1.0))
        return out

    def states_to_world(self, q: np.ndarray) -> np.ndarray:
        """States ``(N, n)`` with ``q[:, 0:2]`` in the world frame (a copy)."""
        q = np.array(q, dtype=float)
        if not self.identity:
            q[:, 0] += self.offset[0]
            q[:, 1] += self.offset[1]
        return q
