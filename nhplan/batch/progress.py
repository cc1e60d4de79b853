"""What a batch tells its user as it goes: a line per finished case, or one live line on stderr
(done, failed, total, rate, ETA) with the failed cases printed above it."""

from __future__ import annotations

from collections.abc import Callable

from .jobs import DONE_STATUSES, Job, Row, row_medians


class ProgressLine:
    """One live line on stderr for a batch: cases done of total, failed, rate and ETA."""

    def __init__(self, name: str, total: int, done: int, stream=None):
        import sys

        from tqdm import tqdm

        self.stream = stream or sys.stderr
        self.failed = 0
        self.bar = tqdm(
            total=total,
            initial=done,
            desc=name,
            unit="case",
            file=self.stream,
            dynamic_ncols=True,
            smoothing=0.1,
            bar_format="{desc}: {n_fmt}/{total_fmt} done{postfix} | {rate_fmt} | ETA {remaining}",
            postfix="0 failed",
        )

    def advance(self, ok: bool) -> None:
        if not ok:
            self.failed += 1
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self.bar.update(1)

    def write(self, line: str) -> None:
        self.bar.write(line, file=self.stream)

    def close(self) -> None:
        self.bar.close()


class BatchReport:
    """The progress of one batch.

    Args:
        name: the batch's name (the live line's label).
        total: cases of the batch.
        done: cases already done (skipped).
        progress: ``progress(line)`` for the lines, or None to say nothing.
        live: one live :class:`ProgressLine` instead of a line per finished case.
    """

    def __init__(
        self,
        name: str,
        total: int,
        done: int,
        progress: Callable[[str], None] | None,
        live: bool,
    ):
        self.total = total
        self.done = done
        self.bar = ProgressLine(name, total, done) if live else None
        self.say: Callable[[str], None] = (
            self.bar.write if self.bar is not None else progress or (lambda line: None)
        )

    def case(self, job: Job, rows: list[Row]) -> None:
        """A case is recorded (the executors' ``on_rows``)."""
        self.done += 1
        r = rows[0]
        extra = f" error {r.error:.2e}" if isinstance(r.error, float) else ""
        msg = f" ({r.message})" if r.status not in DONE_STATUSES else ""
        ok = all(row.status in ("converged", "done") for row in rows)
        if self.bar is None or not ok:
            self.say(f"[{self.done}/{self.total}] {job.name}: {r.status}{extra}{msg}")
        if self.bar is not None:
            self.bar.advance(ok)

    def close(self) -> None:
        """End the live line (the lines said after it go to the same stream)."""
        if self.bar is not None:
            self.bar.close()


def summary_line(rows: list[dict]) -> str:
    """The batch's last word: how many rows of each status of how many, and the medians,
    e.g. ``summary: converged 20 of 20; median 7 iterations, 0.21 s, error 3.1e-05``."""
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    told = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    m = row_medians(rows)
    parts = []
    if m["iterations"] is not None:
        parts.append(f"{m['iterations']:g} iterations")
    if m["wall_time_s"] is not None:
        parts.append(f"{m['wall_time_s']:.3g} s")
    if m["error"] is not None:
        parts.append(f"error {m['error']:.1e}")
    if m["max_drift"] is not None:
        parts.append(f"max drift {m['max_drift']:.1e}")
    median = f"; median {', '.join(parts)}" if parts else ""
    return f"summary: {told} of {len(rows)}{median}"
