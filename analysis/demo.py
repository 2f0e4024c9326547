"""Moved to :mod:`analysis.app.demo` (``make demo``); ``python -m analysis.demo`` still works."""

import warnings

from analysis.app.demo import main

if __name__ == "__main__":
    warnings.warn("python -m analysis.demo has moved to analysis.app.demo", DeprecationWarning, 1)
    raise SystemExit(main())
