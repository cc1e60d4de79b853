"""Load or compile nhplan's kernels in a background thread while a run loads its robot.

Apart from :mod:`nhplan.compile_cache` (which :mod:`nhplan.systems.kernels` imports to place
its disk cache) because it imports the kernels, and only inside the thread: the caller's
own imports and the numba start-up then overlap.
"""

from __future__ import annotations

import logging
import threading

log = logging.getLogger("nhplan.compile")


def warm_up_in_background() -> threading.Thread:
    """Start :func:`nhplan.systems.kernels.warm_up` in a daemon thread and return it.

    A run's first evaluation then finds the kernels compiled (numba serialises compilation
    under its own lock, so a call that arrives first simply waits). What overlaps is numba's
    start-up and its cache loading or compiling with the caller's imports and robot loading.
    A failure here is only logged: the run compiles on its first call as it would anyway.
    """

    def work():
        try:
            from .systems import kernels

            kernels.warm_up()
        except Exception:  # noqa: BLE001 -- never fail a run from the warm-up thread
            log.debug("kernel warm-up failed; compiling on first use", exc_info=True)

    thread = threading.Thread(target=work, name="nhplan-kernel-warm-up", daemon=True)
    thread.start()
    return thread
