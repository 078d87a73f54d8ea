"""Compatibility re-export: the trajectory moved to ``agsim_motion.trajectory`` (issue 19, one home)."""
from agsim_motion.trajectory import *  # noqa: F401,F403
from agsim_motion.trajectory import _coefs, _eval, _segment_coefs, CHUNK  # noqa: F401
