"""Moved to :mod:`analysis.app.optimal_report`; this old path still works, with a DeprecationWarning."""

from finsler._compat import moved_module

moved_module(__name__, "analysis.app.optimal_report")
