"""The thesis' Ch. V experiments (definitions, runs, plots). See ``definitions`` for every parameter."""
