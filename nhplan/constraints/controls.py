r"""Caps on the controls and on their time derivatives, held on the whole motion.

Speed limits (:class:`SpeedLimits`). For a cap :math:`c_i > 0` on control ``u_i`` [its unit],

.. math::  g = u_i - c_i \le 0, \qquad g = -u_i - c_i \le 0,

with :math:`\partial g / \partial u = \pm e_i` and :math:`\partial g / \partial q = 0`: caps
for URDFs that set no joint velocity limits (a differential drive's ``v`` and ``omega``).

Acceleration limits (:class:`AccelerationLimits`). The same rows on :math:`\dot u_i`
[unit/s]. With ``u(t) = P(t) lambda`` the rate :math:`\dot u = \dot P(t) \lambda` is linear in
the coefficients and does not depend on the state, so its constraint is a function of
``u'`` alone: its :attr:`~nhplan.constraints.base.Constraint.rate` is True and the planner
passes it ``u'`` at the RK4 stage times where other constraints get ``u``
(:func:`~nhplan.constraints.augment.rate_windows`).

Control names. A cap is keyed by the control's name without its unit
(``system.control_names``): ``v``, ``omega`` for the differential drive and the mobile
manipulator's base; ``v`` and ``delta'`` for the car, whose steering rate is also
``steering_rate``; an arm joint's rate ``arm_1_joint'``, also its joint name ``arm_1_joint``.
:func:`control_index` gives every accepted name.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InputError
from .base import Constraint, as_batch

#: other accepted names of a control, by its name without unit
ALIASES = {"delta'": ("steering_rate",)}


def _bare(label: str) -> str:
    """``"v [m/s]"`` -> ``"v"``."""
    return label.split(" [", 1)[0]


def _unit(label: str) -> str:
    """``"v [m/s]"`` -> ``"m/s"`` (``""`` without one)."""
    head, _, tail = label.partition(" [")
    return tail.rstrip("]") if tail else ""


def control_index(system) -> dict[str, int]:
    """Every name a cap may use for a control of ``system``, mapped to the control's index:
    its name without unit, its :data:`ALIASES`, and for a joint rate (``arm_1_joint'``) the
    joint's name."""
    out: dict[str, int] = {}
    for i, label in enumerate(system.control_names):
        name = _bare(label)
        out[name] = i
        for alias in ALIASES.get(name, ()):
            out[alias] = i
        if name.endswith("'") and name not in ALIASES:
            out[name[:-1]] = i
    return out


def control_choices(system) -> tuple[str, ...]:
    """The controls' names without unit, in order (what a message lists as valid)."""
    return tuple(_bare(label) for label in system.control_names)


def resolve_caps(system, caps, what: str) -> dict[int, float]:
    """``caps`` (control name -> number > 0) as control index -> cap.

    Raises:
        InputError: an unknown name (the valid ones listed) or a cap that is not a finite
            number > 0, naming ``what.name``.
    """
    if not isinstance(caps, dict):
        raise InputError(f"{what}: expected a mapping control name -> number > 0, found {caps!r}")
    index = control_index(system)
    out: dict[int, float] = {}
    for name, cap in caps.items():
        if name not in index:
            valid = ", ".join(control_choices(system))
            raise InputError(
                f"{what}: expected a control of the {system.kind} system ({valid}), found {name!r}"
            )
        if isinstance(cap, bool) or not isinstance(cap, (int, float, np.floating, np.integer)):
            raise InputError(f"{what}.{name}: expected a number > 0, found {cap!r}")
        if not (math.isfinite(float(cap)) and float(cap) > 0.0):
            raise InputError(f"{what}.{name}: expected a finite number > 0, found {cap!r}")
        i = index[name]
        if i in out:
            raise InputError(f"{what}.{name}: expected one cap per control, found two for it")
        out[i] = float(cap)
    return dict(sorted(out.items()))


class _Caps(Constraint):
    """``+-x_i - c_i <= 0`` for the capped entries ``i`` of a vector ``x`` (the controls or
    their rates), in control order, ``+`` then ``-``."""

    kind = "limit"
    _what = "SpeedLimits"

    def __init__(self, system, caps):
        self.system = system
        resolved = resolve_caps(system, caps, self._what)
        self.index = np.array(list(resolved), dtype=int)
        self.caps = np.array(list(resolved.values()), dtype=float)
        self.names = tuple(
            f"{sgn}{self._label(system.control_names[i])} <= {c:.6g} [{self._units(i)}]"
            for i, c in resolved.items()
            for sgn in ("+", "-")
        )

    def _label(self, label: str) -> str:
        return _bare(label)

    def _units(self, i: int) -> str:
        return _unit(self.system.control_names[i])

    def caps_array(self) -> np.ndarray:
        """The caps per control ``(m,)``, ``inf`` where none."""
        out = np.full(self.system.m, np.inf)
        out[self.index] = self.caps
        return out

    def values(self, Q, U):
        Q, U = as_batch(Q, U)
        x = U[:, self.index]
        out = np.empty((U.shape[0], 2 * self.index.size))
        out[:, 0::2] = x - self.caps
        out[:, 1::2] = -x - self.caps
        return out

    def jacobians(self, Q, U):
        Q, U = as_batch(Q, U)
        N, k = U.shape[0], self.index.size
        du = np.zeros((N, 2 * k, U.shape[1]))
        rows = np.arange(k)
        du[:, 2 * rows, self.index] = 1.0
        du[:, 2 * rows + 1, self.index] = -1.0
        return np.zeros((N, 2 * k, Q.shape[1])), du


class SpeedLimits(_Caps):
    r"""Caps on the controls: :math:`|u_i| \le c_i` [the control's unit] (module doc).

    Args:
        system: a :class:`~nhplan.systems.base.System`.
        caps: control name (module doc) -> cap > 0.

    Attributes:
        index: the capped controls, ``(k,)``; caps: their caps ``(k,)``.

    Raises:
        InputError: an unknown control name or a cap that is not a finite number > 0.
    """

    _what = "SpeedLimits"


class AccelerationLimits(_Caps):
    r"""Caps on the controls' time derivatives: :math:`|\dot u_i| \le c_i` [unit/s]
    (module doc). :meth:`values` and :meth:`jacobians` take ``u'`` where other constraints
    take ``u`` (:attr:`rate` is True).

    Args:
        system: a :class:`~nhplan.systems.base.System`.
        caps: control name (module doc) -> cap > 0 [the control's unit per second].

    Raises:
        InputError: an unknown control name or a cap that is not a finite number > 0.
    """

    rate = True
    _what = "AccelerationLimits"

    def _label(self, label: str) -> str:
        return _bare(label) + "'"

    def _units(self, i: int) -> str:
        unit = _unit(self.system.control_names[i])
        return f"{unit[:-2]}/s^2" if unit.endswith("/s") else f"{unit}/s"
