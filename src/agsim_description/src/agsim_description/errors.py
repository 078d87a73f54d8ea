"""Exceptions raised on bad description input."""


class URDFError(ValueError):
    """The URDF is missing, malformed, or does not contain what was asked for."""


class ConfigError(ValueError):
    """A configuration file is missing or inconsistent with the URDF."""
