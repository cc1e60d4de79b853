r"""How much memory a run needs, estimated before anything is allocated.

A run's arrays grow with the number of RK4 steps ``N``: the endogenous space keeps the basis
on the ``N + 1`` nodes and the midpoints, and ``p_k p_k^T`` for the metric; every evaluation
rolls out the states and controls, and the reference (NumPy) rollout keeps the RK4 stage
values (states ``4 N n``, ``G`` at the stages ``4 N n m``, controls and basis); a run that
keeps the sensitivities holds ``(N + 1) n s`` of them on the nodes and, for constraints, ``4 N n
s`` at the stage points; the metric evaluates ``F`` on
every node (``(N + 1) m^2``); and the result keeps the motion of each inverse, the page its
Pinocchio configurations. :func:`run_bytes` adds these up (8 bytes a float, every term an
upper bound of what the code allocates at once), :func:`check_run_memory` refuses a run whose
estimate exceeds the machine's memory, as a :class:`~nhplan.exceptions.ConfigError` naming
``steps`` with the estimate and what the machine has.
"""

from __future__ import annotations

import os

from .exceptions import ConfigError

_FLOAT = 8  # bytes


def run_bytes(n: int, m: int, s: int, steps: int, nq: int | None = None, inverses: int = 1) -> int:
    r"""Estimated peak bytes of a run with ``steps`` RK4 steps.

    Args:
        n, m: state and input dimensions of the system.
        s: number of coefficients, ``m`` times the basis functions per input ``sp``.
        steps: RK4 steps ``N``.
        nq: length of Pinocchio's configuration (the page's frames); default ``n``.
        inverses: motions kept at once (one per inverse of the run).

    Returns:
        An upper bound of the bytes the run allocates, as an int.
    """
    N = int(steps)
    K = N + 1  # nodes
    sp = max(1, s // max(1, m))
    nq = n if nq is None else nq
    space = K + N + K * sp + N * sp + K + K * sp + K * sp * sp  # t, t_mid, p, p_mid, w, wp, pp
    rollout = K * n + K * m + N * m  # Q, u on nodes and midpoints
    stages = 4 * N * n + 4 * N * n * m + 4 * N * m + 4 * N * sp  # RK4 stages: q, G, u, p
    sensitivities = K * n * s + 4 * N * n * s  # S on every node and every stage point
    metric = 2 * K * m * m  # F on every node, and its weighted copy
    kept = inverses * (K * (1 + n + m) + K * nq)  # the motions and the page's configurations
    return _FLOAT * (space + rollout + stages + sensitivities + metric + kept)


def machine_bytes() -> int | None:
    """The machine's physical memory [bytes] (``os.sysconf``), or None where unknown."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    if pages <= 0 or size <= 0:
        return None
    return int(pages) * int(size)


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_run_memory(
    n: int,
    m: int,
    s: int,
    steps: int,
    nq: int | None = None,
    inverses: int = 1,
    source: str | None = None,
    available: int | None = None,
) -> int:
    """Refuse a run whose :func:`run_bytes` exceeds ``available`` (default: the machine's).

    Returns:
        The estimate [bytes].

    Raises:
        ConfigError: naming ``steps``, with the estimate and the memory available.
    """
    need = run_bytes(n, m, s, steps, nq, inverses)
    have = machine_bytes() if available is None else int(available)
    if have is not None and need > have:
        per_step = need / max(1, steps)
        fits = max(1, int(have / per_step))
        raise ConfigError(
            "steps",
            f"a run that fits in memory: {steps} steps need about {_gib(need)} "
            f"(n={n}, m={m}, s={s}) but this machine has {_gib(have)}; "
            f"at most about {fits} steps fit",
            steps,
            source=source,
        )
    return need
