"""Moved to :mod:`finsler.testing`; this old path still works, with a DeprecationWarning."""

from finsler._compat import moved_module

moved_module(__name__, "finsler.testing")
