"""Timing scripts (this folder) and validation studies (studies/): run them as modules from the repository root, see README.md."""
