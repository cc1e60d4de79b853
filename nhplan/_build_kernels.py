"""Compile nhplan's numba kernels when pip builds nhplan, so that the first run after
``pip install .`` loads them instead of compiling them (seconds).

Named in ``pyproject.toml`` (``[tool.setuptools.cmdclass] build_py``; setuptools loads this
file by its path, without importing the rest of nhplan, and it is in the sdist as part of the
package; nothing imports it at run time): after setuptools has
copied the package into its build folder, :class:`BuildPy` runs
:func:`nhplan.systems.kernels.precompile` in a subprocess, with numba's cache pointed at
``<build>/nhplan/_compiled`` and ``build.json`` next to it (numba, NumPy, Python, machine).
The wheel carries that folder; at run time :func:`nhplan.compile_cache.seed` copies it into
the per-user cache folder when the versions match (numba also checks the CPU of every entry),
else nhplan compiles on first use, as it does without it.

The subprocess imports only ``nhplan/compile_cache.py`` and the package
``nhplan/systems/kernels/`` (numba and NumPy are the build's requirements), under stand-in
parent packages, so nothing
else of nhplan (Pinocchio, ...) needs to be installed to build. It is skipped for editable
installs (their first run compiles into the user cache, as a checkout always did) and when
``NHPLAN_NO_PRECOMPILE`` is set; a failure only warns: the wheel is then one without
precompiled kernels.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools.command.build_py import build_py

_PRECOMPILE = r"""
import json, os, sys, types
lib, target = sys.argv[1], sys.argv[2]
for name in ("nhplan", "nhplan.systems"):
    pkg = types.ModuleType(name)
    pkg.__path__ = [os.path.join(lib, *name.split("."))]
    sys.modules[name] = pkg
os.environ["NHPLAN_CACHE_DIR"] = target
from nhplan import compile_cache
from nhplan.systems import kernels
if kernels.CACHE_DIR is None:
    sys.exit("cannot write " + target)
count = kernels.precompile()
with open(os.path.join(target, compile_cache.BUILD_INFO), "w") as f:
    json.dump(compile_cache.build_info(), f)
print(f"nhplan build: {count} kernel specialisations compiled into {target}")
"""


def precompile_into(lib) -> tuple[bool, str]:
    """Compile the kernels of the package copy under ``lib`` (``lib/nhplan/...``) into
    ``lib/nhplan/_compiled``; returns ``(done, message)``."""
    lib = Path(lib).resolve()
    if not (lib / "nhplan" / "systems" / "kernels" / "__init__.py").is_file():
        return False, f"no nhplan/systems/kernels/ under {lib}"
    target = lib / "nhplan" / "_compiled"
    shutil.rmtree(target, ignore_errors=True)  # a reused build folder: no stale kernels
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    cmd = [sys.executable, "-c", _PRECOMPILE, str(lib), str(target)]
    try:
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=1800)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, str(exc)
    if done.returncode != 0:
        return False, " | ".join((done.stderr or done.stdout).strip().splitlines()[-3:])
    return True, done.stdout.strip()


class BuildPy(build_py):
    """setuptools' ``build_py``, then the kernels compiled into the build folder."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or os.environ.get("NHPLAN_NO_PRECOMPILE"):
            return
        print("nhplan: compiling the numba kernels (about 20 s)", file=sys.stderr)
        ok, message = precompile_into(self.build_lib)
        if not ok:
            message = f"nhplan: kernels not precompiled, the first run compiles them: {message}"
        print(message, file=sys.stderr)
