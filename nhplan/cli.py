"""The ``nhplan`` command: ``run``, ``batch``, ``view``, ``inspect`` (README).

Exit codes: 0 done (every plan converged), 1 a plan did not converge, an immobilization
stopped early at a singular configuration, or a batch case failed,
2 bad input (one line on stderr, no traceback), 3 internal error (traceback only with
``--debug``), 130 interrupted (Ctrl-C / SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
import time
import traceback
from pathlib import Path

from .exceptions import NhplanError, os_error_text

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

_EXAMPLES = {
    "run": "example:\n  nhplan run configs/ball_planning.yaml --out out/ball",
    "batch": (
        "examples:\n  nhplan batch configs/batch_ball_goals.yaml --out out/goals --workers 2\n"
        "  nhplan batch configs/batch_ball_goals.yaml --out out/goals "
        "--scheduler tcp://127.0.0.1:8786"
    ),
    "view": "example:\n  nhplan view out/ball          # then open the printed URL",
    "inspect": (
        "examples:\n  nhplan inspect urdf/pioneer2dx.urdf --system differential_drive\n"
        "  nhplan inspect urdf/rolling_ball.urdf --system rolling_ball "
        "--q0 0 0 0 0.785 1.571 --json"
    ),
}


class _Reporter:
    """Progress on stderr, silenced by ``--quiet``; throttled to a line every ~second."""

    def __init__(self, quiet: bool, stream=None):
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self._last = 0.0

    def line(self, text: str) -> None:
        if not self.quiet:
            print(text, file=self.stream, flush=True)

    def iteration(self, inverse: str, iteration: int, error: float) -> None:
        now = time.monotonic()
        if self.quiet or (iteration > 1 and now - self._last < 1.0):
            return
        self._last = now
        self.line(f"[{inverse}] iteration {iteration:6d}  error {error:.3e}")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="nhplan",
        description="Motion planning for non-holonomic robots with the dynamically consistent "
        "Jacobian inverse in the endogenous configuration space.",
        epilog="examples:\n"
        + "\n".join(line for text in _EXAMPLES.values() for line in text.splitlines()[1:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from . import __version__

    p.add_argument("--version", action="version", version=f"nhplan {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def add(name, help_):
        sp = sub.add_parser(
            name,
            help=help_,
            description=help_,
            epilog=_EXAMPLES[name],
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        sp.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
        sp.add_argument(
            "--debug", action="store_true", help="tracebacks on internal errors, warnings in full"
        )
        return sp

    r = add("run", "run one YAML run and write its result files")
    r.add_argument("config", help="the run file (YAML; every key in docs/schema.md)")
    r.add_argument("--out", "-o", help="output folder (default: out/<name>)")

    b = add("batch", "run the cases of a batch file, in processes or on a Dask cluster")
    b.add_argument("config", help="the batch file (base + sweep or cases; docs/schema.md)")
    b.add_argument("--out", "-o", help="output folder (default: out/<name>)")
    b.add_argument("--workers", "-j", type=int, default=None, help="processes (default: cores)")
    b.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    b.add_argument("--force", action="store_true", help="rerun cases already done")
    b.add_argument(
        "--case-time-limit",
        type=float,
        default=None,
        help="stop a case after this many seconds [s] (local processes and Dask workers)",
    )

    v = add("view", "serve a run's animation on 127.0.0.1 until Ctrl-C")
    v.add_argument("dir", help="a run's output folder (holding animation.html)")
    v.add_argument("--port", type=int, default=7000, help="port (default 7000; 0: any free)")

    i = add("inspect", "show what the constraint layer derived from a URDF")
    i.add_argument("urdf", help="the URDF file, or erd:SUBPATH in example-robot-data")
    i.add_argument("--system", required=True, help="system kind, e.g. differential_drive")
    i.add_argument("--q0", type=float, nargs="+", help="state at which G and F are shown")
    i.add_argument("--json", action="store_true", help="print JSON instead of text")
    _add_robot_flags(i)
    return p


# -- the robot: options of inspect, one flag per YAML robot: key -------------------------------
#: YAML robot key -> inspect flag, for messages
_ROBOT_FLAGS = {
    "system": "--system",
    "frame": "--frame",
    "joints": "--joints",
    "fixed": "--fixed",
    "wheels": "--wheels",
    "heading": "--heading",
    "wheel_radius": "--wheel-radius",
    "package_dirs": "--package-dir",
}


def _add_robot_flags(i: argparse.ArgumentParser) -> None:
    g = i.add_argument_group("robot options (the YAML robot: keys)")
    g.add_argument("--frame", help="output frame (manipulator, mobile_manipulator)")
    g.add_argument("--joints", nargs="+", metavar="JOINT", help="arm joints that move")
    g.add_argument(
        "--fixed", nargs="+", metavar="JOINT=VALUE", help="values of joints held still [rad, m]"
    )
    g.add_argument("--wheels", nargs=2, metavar=("LEFT", "RIGHT"), help="the driven pair's joints")
    g.add_argument("--heading", action="store_true", help="output also the base heading")
    g.add_argument("--wheel-radius", type=float, metavar="R", help="radius [m] of mesh-only wheels")
    g.add_argument(
        "--package-dir",
        action="append",
        metavar="DIR",
        help="where package://NAME/... is looked up (repeatable; also ROS_PACKAGE_PATH)",
    )


def _robot_options(args) -> dict:
    """The load_system options given as inspect flags."""
    from .config.yaml_io import Checker

    opts: dict = {}
    if args.frame:
        opts["frame"] = args.frame
    if args.joints:
        opts["joints"] = args.joints
    if args.fixed:
        fixed = {}
        for item in args.fixed:
            name, sep, value = item.partition("=")
            if not sep or not name:
                raise NhplanError(f"--fixed: expected JOINT=VALUE, found {item!r}")
            fixed[name] = Checker(None).number(value, f"--fixed {name}")
        opts["fixed"] = fixed
    if args.wheels:
        opts["wheels"] = list(args.wheels)
    if args.heading:
        opts["heading"] = True
    if args.wheel_radius is not None:
        opts["wheel_radius"] = args.wheel_radius
    if args.package_dir:
        opts["package_dirs"] = list(args.package_dir)
    return opts


def _as_flag(exc):
    """A ConfigError on a ``robot.KEY`` path, re-worded with the inspect flag."""
    from .exceptions import ConfigError

    if not isinstance(exc, ConfigError) or not exc.path.startswith("robot."):
        return exc
    key = exc.path[len("robot.") :]
    head = key.split(".")[0].split("[")[0]
    if head not in _ROBOT_FLAGS:
        return exc
    return ConfigError(_ROBOT_FLAGS[head] + key[len(head) :], exc.expected, exc.found, exc.source)


def _warnings_as_lines(command: str, debug: bool = False) -> None:
    """nhplan's warnings (a mesh that does not resolve, ...) as one line each on stderr,
    ``nhplan <command>: warning: ...``; with ``debug`` a warning's full ``details`` follow."""
    import warnings

    from .exceptions import NhplanWarning

    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, NhplanWarning):
            text = " ".join(str(message).split())
            print(f"nhplan {command}: warning: {text}", file=sys.stderr, flush=True)
            details = " ".join(str(getattr(message, "details", "")).split())
            if debug and details and details != text:
                print(f"nhplan {command}: warning: {details}", file=sys.stderr, flush=True)
        else:
            previous(message, category, filename, lineno, file, line)

    warnings.showwarning = show


# ---------------------------------------------------------------------------------------------
def _out_folder(option: str | None, default: Path) -> Path:
    """``--out`` (or ``default``) as a folder that can be created: refuse, as bad input, a path
    that is, or lies under, an existing file."""
    out = Path(option) if option else default
    for p in (out, *out.parents):
        if p.exists() and not p.is_dir():
            what = "an existing file" if p == out else f"under the existing file {str(p)!r}"
            raise NhplanError(
                f"--out: expected a folder (new or existing), found {what}: {str(out)!r}; "
                "choose another --out"
            )
    return out


def _cmd_run(args, rep: _Reporter) -> int:
    from .cli_progress import PlanProgress
    from .warm_up import warm_up_in_background

    warm_up_in_background()  # numba loads/compiles the kernels while the robot loads
    from .atomic import folder_lock
    from .config import load_run
    from .run import execute_run

    config = load_run(args.config)
    out = _out_folder(args.out, Path("out") / config.name)
    _refuse_overwriting(Path(args.config), out, config.task.inverse)
    rep.line(f"nhplan run: {config.name} ({config.robot.system}, {config.task.kind}) -> {out}")
    total = getattr(config.task.options, "max_iterations", None)
    bar = PlanProgress(total=total, stream=rep.stream, enabled=None if not rep.quiet else False)
    code = EXIT_OK

    def report(o) -> None:  # as soon as an inverse is solved, before its plots
        nonlocal code
        bar.close()
        for line in config.task.result_lines(o.inverse, o.record, o.completed, o.reason):
            rep.line(line)
        if not config.task.succeeded(o.record, o.completed):
            code = EXIT_NOT_CONVERGED
        for w in o.warnings:
            rep.line(f"[{o.inverse}] warning: {w}")

    try:
        with folder_lock(out):  # a second run into out is refused, not interleaved
            execute_run(config, out, progress=bar, on_outcome=report, notify=_warning_line)
    finally:
        bar.close()
    rep.line(f"wrote {out}")
    return code


def _refuse_overwriting(run_file: Path, out: Path, inverses) -> None:
    """Refuse an ``--out`` where the run's files would replace the run file itself (e.g.
    ``nhplan run d/config.yaml --out d``)."""
    from .atomic import INCOMPLETE, LOCK_NAME

    names = ("config.yaml", "animation.html", "comparison.png", INCOMPLETE, LOCK_NAME)
    source = run_file.resolve()
    for written in [out / n for n in names] + [out / inv for inv in inverses]:
        target = written.resolve()
        if source == target or target in source.parents:
            raise NhplanError(
                f"--out: the run writes {str(written)!r}, which is the run file "
                f"{str(run_file)!r} itself; choose another --out"
            )


def _warning_line(text: str) -> None:
    """A warning of the run (shown even with ``--quiet``): one line on stderr."""
    print(f"nhplan run: warning: {text}", file=sys.stderr, flush=True)


def _cmd_batch(args, rep: _Reporter) -> int:
    from .batch import run_batch, summary_line
    from .config import load_batch

    if args.workers is not None and args.workers < 1:
        raise NhplanError(f"--workers: expected an integer >= 1, found {args.workers}")
    if args.case_time_limit is not None and not args.case_time_limit > 0:
        raise NhplanError(
            f"--case-time-limit: expected a time > 0 [s], found {args.case_time_limit}"
        )
    if args.scheduler is not None:
        from .batch.cluster import check_scheduler_address

        check_scheduler_address(args.scheduler)
    batch = load_batch(args.config)
    out = _out_folder(args.out, Path("out") / batch.name)
    rep.line(f"nhplan batch: {batch.name}, {len(batch.cases)} cases -> {out}")
    summary = run_batch(
        batch,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        force=args.force,
        progress=rep.line,
        case_time_limit=args.case_time_limit,
        progress_line=not args.quiet and sys.stderr.isatty(),
    )
    rep.line(summary_line(summary.rows))
    rep.line(f"wrote {out / 'summary.csv'} and {out / 'summary.json'}")
    if summary.interrupted:
        return EXIT_INTERRUPTED
    return (
        EXIT_OK
        if all(r["status"] in ("converged", "done") for r in summary.rows)
        else EXIT_NOT_CONVERGED
    )


def _cmd_view(args, rep: _Reporter) -> int:
    from .viz.server import serve

    folder = Path(args.dir)
    page = folder / "animation.html"
    if not page.is_file():
        raise NhplanError(f"{folder}: expected a run folder with animation.html, found none")
    if not 0 <= args.port <= 65535:
        raise NhplanError(f"--port: expected 0..65535, found {args.port}")

    def ready(url: str) -> None:
        print(f"serving {page} at {url}  (Ctrl-C to stop)", flush=True)

    serve(folder, port=args.port, ready=ready)
    rep.line("nhplan view: stopped")
    return EXIT_OK


def _cmd_inspect(args, rep: _Reporter) -> int:
    import numpy as np

    from .exceptions import ConfigError
    from .systems import load_system
    from .systems.inspect import inspect_json, inspect_text

    opts = _robot_options(args)
    try:
        system = load_system(args.urdf, kind=args.system, **opts)
    except ConfigError as exc:
        raise _as_flag(exc) from None
    q0 = None
    if args.q0 is not None:
        q0 = np.asarray(args.q0, dtype=float)
        if q0.shape != (system.n,):
            raise NhplanError(
                f"--q0: expected {system.n} finite numbers (n of {args.system}), "
                f"found {len(args.q0)}"
            )
        bad = np.flatnonzero(~np.isfinite(q0))
        if bad.size:
            raise NhplanError(f"--q0[{bad[0]}]: expected a finite number, found {q0[bad[0]]}")
    if args.json:
        print(json.dumps(inspect_json(system, q0), indent=2, allow_nan=False))
    else:
        print(inspect_text(system, q0))
    return EXIT_OK


_COMMANDS = {"run": _cmd_run, "batch": _cmd_batch, "view": _cmd_view, "inspect": _cmd_inspect}


def _raise_interrupt(signum, frame):  # SIGTERM behaves like Ctrl-C: stop cleanly
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nhplan`` console script; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    rep = _Reporter(getattr(args, "quiet", False))
    logging.basicConfig(level=logging.WARNING, format="nhplan: %(message)s")
    _warnings_as_lines(args.command, getattr(args, "debug", False))
    if not getattr(args, "quiet", False):  # "compiling nhplan's kernels, once" (compile_cache)
        logging.getLogger("nhplan.compile").setLevel(logging.INFO)
    old = None
    try:
        old = signal.signal(signal.SIGTERM, _raise_interrupt)
    except ValueError:  # not the main thread (e.g. called from a test thread)
        old = None
    try:
        return _COMMANDS[args.command](args, rep)
    except NhplanError as exc:
        msg = " ".join(str(exc).split())
        print(f"nhplan {args.command}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"nhplan {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # a folder that cannot be written, a full disk, ...
        print(f"nhplan {args.command}: error: {os_error_text(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # an internal error: short message, traceback with --debug
        if getattr(args, "debug", False):
            traceback.print_exc()
        print(
            f"nhplan {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(rerun with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
