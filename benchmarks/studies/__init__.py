"""Validation studies behind docs/validation/ and the twin's convergence laws: run them as modules from the repository root, see ../README.md."""
