"""``rectform report``: a static HTML page over the runs and sweeps of an output folder."""

from __future__ import annotations

from sim.report.collect import ReportError
from sim.report.page import INDEX_FILE, write_report

__all__ = ["INDEX_FILE", "ReportError", "write_report"]
