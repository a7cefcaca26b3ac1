"""The loop: the one place that knows about time. ``engine`` (input source
-> rider stage -> fixed physics steps -> listeners; the pacer against a wall
clock), ``trace`` (scripted inputs), ``log`` (CSV/NPZ logs), ``config`` (the
configuration in force), ``progress`` (a progress bar)."""
