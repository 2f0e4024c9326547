"""Moved to :mod:`analysis.output.optimal_recording`; this old path still works, with a DeprecationWarning."""

from finsler._compat import moved_module

moved_module(__name__, "analysis.output.optimal_recording")
