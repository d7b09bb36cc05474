"""Physical constants used throughout labwave (SI units)."""

GRAVITY = 9.81
"""Gravitational acceleration g [m/s²] (the value of the seed paper and of its reference numbers)."""

WATER_DENSITY = 1000.0
"""Reference density of fresh water ρ₀ [kg/m³] (seed §5)."""

WATER_KINEMATIC_VISCOSITY = 1.0e-6
"""Kinematic viscosity of water ν at about 20 °C [m²/s]."""

HIGHEST_WAVE_EPSILON = 0.8332
"""ε = A/d of the highest solitary wave (Longuet-Higgins & Fenton 1974): none exists above it."""

FASTEST_FROUDE = 1.294211
"""Largest c/√(gd) of any solitary wave of the Euler equations, reached near ε ≈ 0.796
(Longuet-Higgins & Fenton 1974; the exact wave of tests/data/reference/exact_solitary_wave.csv)."""
