"""Parameter sweeps (placeholder until the sweep module lands)."""
