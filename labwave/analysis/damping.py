"""Old import path of :mod:`labwave.theory.damping` (Keulegan's damping law), kept for scripts."""

from labwave.theory.damping import keulegan_amplitude, keulegan_loss_pct, keulegan_rate  # noqa: F401
