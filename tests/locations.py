"""Where the repository is, for tests at any depth below ``tests/``."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
