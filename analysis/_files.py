"""Whole-file writes: an output appears complete or not at all, never half-written."""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

__all__ = ["atomic_path"]


@contextlib.contextmanager
def atomic_path(path):
    """A temporary path beside ``path``; moved onto ``path`` only if the block succeeds.

    The temporary name keeps ``path``'s suffix, so that writers which choose the format by
    the suffix (matplotlib, scipy.io) write the right one. On any exception (Ctrl-C too) the
    temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        The final file.

    Yields
    ------
    Path
        Where to write.
    """
    path = Path(path)
    # A fresh name (not mkstemp) so that the writer creates the file with the usual
    # permissions (umask), not mkstemp's owner-only ones.
    temp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.part{path.suffix}")
    try:
        yield temp
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
