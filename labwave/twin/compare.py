"""Old import path of :mod:`labwave.analysis.compare` (lab, twin and theory side by side), kept for scripts."""

from labwave.analysis.compare import (  # noqa: F401
    SourceMetrics,
    compare_table,
    exact_celerity,
    first_run,
    gauge_pulses,
    plot_compare,
    source_metrics,
)
