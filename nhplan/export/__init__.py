"""Files a robot can play: a plan resampled at a fixed rate as ``trajectory.csv`` and as ROS 2
messages in ``trajectory.mcap`` (docs/trajectories.md)."""

from __future__ import annotations

from .files import TOPICS, csv_header, mcap_bytes, write_csv, write_mcap
from .samples import Samples, resample, sample_times

__all__ = [
    "TOPICS",
    "Samples",
    "csv_header",
    "mcap_bytes",
    "resample",
    "sample_times",
    "write_csv",
    "write_mcap",
]
