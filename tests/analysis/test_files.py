"""Atomic writes (analysis.files): a complete file under its name, or nothing at all.

Failures are simulated where they happen on a full disk: inside the writer after part of the
data went out, and at the final flush to disk (``fsync``, where delayed allocation reports
ENOSPC). The reference for "nothing left behind" is the directory listing itself.
"""

import errno
import os

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure

from analysis.files import WriteError, atomic_path, atomic_write, check_target


def listing(path):
    return sorted(p.name for p in path.iterdir())


def test_atomic_write_gives_the_complete_file(tmp_path):
    target = tmp_path / "table.csv"
    with atomic_write(target, newline="") as f:
        f.write("a,b\n1,2\n")
        assert listing(tmp_path) != ["table.csv"]  # still under a temporary name
        assert not target.exists()
    assert target.read_text() == "a,b\n1,2\n"
    assert listing(tmp_path) == ["table.csv"]
    with atomic_write(target, "wb") as f:  # replaces an existing file
        f.write(b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"


def test_failure_mid_write_leaves_nothing_and_names_the_file(tmp_path):
    target = tmp_path / "out.csv"
    with pytest.raises(WriteError, match=r"cannot write '.*out\.csv': No space left") as info:
        with atomic_write(target) as f:
            f.write("half a table")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert info.value.__cause__ is None
    assert listing(tmp_path) == []
    target.write_text("previous")
    with pytest.raises(WriteError):
        with atomic_write(target) as f:
            f.write("new")
            raise OSError(errno.EIO, os.strerror(errno.EIO))
    assert target.read_text() == "previous"  # not clobbered
    assert listing(tmp_path) == ["out.csv"]


def test_other_exceptions_propagate_unchanged_and_clean_up(tmp_path):
    with pytest.raises(KeyError, match="bug"):
        with atomic_path(tmp_path / "x.npy") as tmp:
            np.save(tmp, np.arange(3))
            raise KeyError("bug")
    assert listing(tmp_path) == []


def test_full_disk_at_flush_leaves_nothing(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(WriteError, match="x.txt"):
        with atomic_path(tmp_path / "x.txt") as tmp:
            np.savetxt(tmp, np.eye(2))
    assert listing(tmp_path) == []


def test_savefig_through_atomic_path_keeps_the_format(tmp_path):
    """The temporary name ends in the target's suffix, so savefig writes a PNG (reads back)."""
    fig = Figure(figsize=(2, 1), dpi=50)
    fig.subplots().plot([0, 1], [0, 1])
    target = tmp_path / "fig.png"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp.name.startswith(".")
        fig.savefig(tmp)
    image = matplotlib.image.imread(target)
    assert image.shape[:2] == (50, 100)  # 2 x 1 inches at 50 dpi
    assert listing(tmp_path) == ["fig.png"]


def test_truncated_png_is_never_left(tmp_path, monkeypatch):
    fig = Figure(figsize=(2, 1), dpi=50)
    target = tmp_path / "fig.png"

    def broken(self, fname, **kwargs):
        with open(fname, "wb") as f:
            f.write(b"\x89PNG\r\n")  # the first bytes, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Figure, "savefig", broken)
    with pytest.raises(WriteError, match="fig.png"):
        with atomic_path(target) as tmp:
            fig.savefig(tmp)
    assert listing(tmp_path) == []


def test_targets_that_cannot_be_written(tmp_path):
    with pytest.raises(WriteError, match="does not exist"):
        check_target(tmp_path / "missing" / "x.png")
    with pytest.raises(WriteError, match="is a directory"):
        with atomic_path(tmp_path):
            pass
    with pytest.raises(TypeError, match="path must be a str"):
        check_target(3)
    with pytest.raises(ValueError, match="mode"):
        with atomic_write(tmp_path / "x", "a"):
            pass
    with pytest.raises(WriteError, match=r"cannot write the table '.*x\.csv'"):
        check_target(tmp_path / "no" / "x.csv", what="the table")
    assert listing(tmp_path) == []


def _full_disk(real):
    """A writer that writes part of its file, then fails as a full disk does."""

    def write(path, *args, **kwargs):
        with open(path, "wb") as f:
            f.write(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    return write


@pytest.mark.parametrize("writer", ["export_mat", "to_csv", "plot_optimal_gait_path"])
def test_library_writers_leave_nothing_on_a_full_disk(tmp_path, monkeypatch, writer):
    """Each of the package's own writers goes through analysis.files."""
    import scipy.io
    from matplotlib.figure import Figure as MplFigure

    from analysis import optimize_gait
    from analysis.output.optimal_figures import plot_optimal_gait
    from analysis.sweep import sweep
    from analysis.sysplotter import export_mat
    from systems import purcell, scaled_two_link

    if writer == "export_mat":
        monkeypatch.setattr(scipy.io, "savemat", _full_disk(scipy.io.savemat))
        call = lambda: export_mat(tmp_path / "s.mat", scaled_two_link(), [np.linspace(-1, 1, 5)])  # noqa: E731
    elif writer == "to_csv":
        table = sweep(lambda a: {"value": a}, {"a": [1.0, 2.0]}, progress=False)
        monkeypatch.setattr(os, "replace", _full_disk(os.replace))
        call = lambda: table.to_csv(tmp_path / "t.csv")  # noqa: E731
    else:
        result = optimize_gait(purcell(), "displacement", grid=12, refine=False)
        monkeypatch.setattr(MplFigure, "savefig", lambda self, path, **kw: _full_disk(None)(path))
        call = lambda: plot_optimal_gait(result, tmp_path / "o.png")  # noqa: E731
    with pytest.raises(WriteError, match="No space left"):
        call()
    assert listing(tmp_path) == []
