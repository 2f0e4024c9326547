"""sphinx-gallery scraper: the figures a gallery script saved, shown below the block that saved them.

Every gallery script writes its figures as files into the folder named by the environment
variable ``FINSLER_GALLERY_OUT`` (the tests check exactly these files). After each code block,
the image files that appeared or changed there since the last block are copied to the page.
"""

import os
import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

IMAGE_SUFFIXES = (".png", ".svg", ".jpg")


class SavedFigures:
    """Remembers each file's modification time, so that a figure is shown once per change."""

    def __init__(self):
        self._seen = {}

    def __repr__(self):
        # sphinx-gallery compares configurations by repr between builds.
        return "SavedFigures()"

    def __call__(self, block, block_vars, gallery_conf):
        """Copy the new figures to the gallery's image paths; return their reST."""
        folder = Path(os.environ["FINSLER_GALLERY_OUT"])
        new = []
        for path in sorted(folder.glob("*")) if folder.is_dir() else ():
            if path.suffix not in IMAGE_SUFFIXES:
                continue
            stamp = path.stat().st_mtime_ns
            if self._seen.get(path) != stamp:
                self._seen[path] = stamp
                new.append(path)
        names = []
        for path in new:
            target = Path(next(block_vars["image_path_iterator"])).with_suffix(path.suffix)
            shutil.copyfile(path, target)
            names.append(str(target))
        return figure_rst(names, gallery_conf["src_dir"])


saved_figures = SavedFigures()
