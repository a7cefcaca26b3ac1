"""Teaching: ``analysis`` (eigenvalues against speed, critical speeds, mode
shapes, linear against nonlinear) and ``demos`` (classroom demonstrations
that check their claim on their own log)."""
