"""The thesis' Ch. V experiments (catalogue, definitions, runs). See ``definitions`` for every parameter."""
