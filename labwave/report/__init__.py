"""The run report: one self-contained HTML page of a run, its twins, its drive and the seed's tables.

:func:`report_context` gathers the values (:mod:`labwave.report.context`),
:func:`render_report` renders them with the package's Jinja2 template and
:func:`write_report` writes the page atomically (:mod:`labwave.report.html`).
``labwave report`` is the command.
"""

from labwave.report.context import ReportContext, Table, report_context
from labwave.report.html import WrittenReport, render_report, write_report

__all__ = ["ReportContext", "Table", "WrittenReport", "render_report", "report_context", "write_report"]
