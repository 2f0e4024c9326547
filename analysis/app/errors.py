"""The application's own errors: bad input from a user, reported in one line (exit status 2)."""

from __future__ import annotations

__all__ = ["ConfigError", "UsageError"]


class UsageError(ValueError):
    """Bad command-line input (exit status 2)."""


class ConfigError(ValueError):
    """A system or gait specification is invalid; the message names the file and key."""
