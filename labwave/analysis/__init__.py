"""Analysis of any GaugeDataset (lab, synthetic, twin): the seed paper's measures of a solitary wave.

Pulse metrics (:mod:`~labwave.analysis.pulse`), celerity
(:mod:`~labwave.analysis.celerity`), profile against theory
(:mod:`~labwave.analysis.profile`), repeatability of runs
(:mod:`~labwave.analysis.repeatability`), all of them on a whole dataset
(:mod:`~labwave.analysis.measures`) and lab, twin and theory side by side
(:mod:`~labwave.analysis.compare`). Keulegan's damping law is physics and lives
with the theories (:mod:`labwave.theory.damping`).
"""

from labwave.analysis.celerity import celerity_from_crests, celerity_from_xcorr, xcorr_lag
from labwave.analysis.measures import AnalysisResult, analyse, exact_celerity, format_report, write_table
from labwave.analysis.profile import profile_rms, theory_at_gauge
from labwave.analysis.pulse import MainPulse, TrailingWave, crest, main_pulse, noise_level, tail_ratio, trailing_wave
from labwave.analysis.repeatability import repeatability, with_repeatability

__all__ = [
    "AnalysisResult", "MainPulse", "TrailingWave", "analyse", "celerity_from_crests",
    "celerity_from_xcorr", "crest", "exact_celerity", "format_report", "main_pulse", "noise_level",
    "profile_rms", "repeatability", "tail_ratio", "theory_at_gauge", "trailing_wave", "with_repeatability",
    "write_table", "xcorr_lag",
]
