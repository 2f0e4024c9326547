"""sphinx-gallery scraper: the figures a gallery script saved, shown below the block that saved them.

Every gallery script writes its figures as files into the folder named by the environment
variable ``FINSLER_GALLERY_OUT`` (the tests check exactly these files). After each code block,
the image files there are moved to the page's images, so each appears once, below the block
that wrote it; other files (the rerun recording, the CSV) stay in the folder, which is part of
the built site.
"""

import os
import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

IMAGE_SUFFIXES = (".png", ".svg", ".jpg")


def saved_figures(block, block_vars, gallery_conf):
    """Move the figures saved by the block just run to the gallery's images; return their reST."""
    folder = Path(os.environ["FINSLER_GALLERY_OUT"])
    saved = sorted(p for p in folder.glob("*") if p.suffix in IMAGE_SUFFIXES)
    names = []
    for path in saved:
        target = Path(next(block_vars["image_path_iterator"])).with_suffix(path.suffix)
        shutil.move(path, target)
        names.append(str(target))
    return figure_rst(names, gallery_conf["src_dir"])
