"""Sphinx configuration of the documentation site (``make docs``; output in ``docs/_build/html``).

The pages are the Markdown files of ``docs/`` (through myst-parser), the API reference is
generated from the numpydoc docstrings (autosummary + numpydoc), and the gallery is
``docs/gallery/*.py`` run by sphinx-gallery. Warnings are errors (``-W`` in the Makefile).
"""

import importlib.metadata
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))  # gallery_scraper

project = "finsler-locomotion"
author = "finsler-locomotion contributors"
copyright = "the finsler-locomotion contributors (MIT licence)"  # noqa: A001 (Sphinx's name)
release = version = importlib.metadata.version("finsler-locomotion")

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "gallery/README.txt", "**.ipynb_checkpoints", "api/generated/*.md"]
templates_path = ["_templates"]
root_doc = "index"

# Markdown pages: $...$ and $$...$$ maths as in docs/math.md; headings get anchors for links.
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# API reference: one page per module, generated from the docstrings.
autosummary_generate = True
autosummary_imported_members = False
autodoc_typehints = "none"  # numpydoc sections carry the types, shape=[..., m]
autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autosummary lists them; avoids duplicate stubs
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# The gallery: each script runs once per build with quick settings; its figures appear below
# its code, and `docs/gallery/*.py` are also run by tests/test_gallery.py.
sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_gallery",
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"/_",
    # The scripts save their figures (the project draws on matplotlib Figures, not pyplot):
    # the scraper shows each figure a code block wrote into the output folder.
    "image_scrapers": ("gallery_scraper.saved_figures",),
    "matplotlib_animations": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "write_computation_times": False,  # would write docs/sg_execution_times.rst
    "plot_gallery": "True",
}

html_theme = "furo"
html_title = f"finsler-locomotion {release}"
html_static_path = []


def _gallery_output(app):
    """Gallery scripts write their files (figures, the rerun recording) into the built site."""
    os.environ["FINSLER_GALLERY_OUT"] = str(Path(app.outdir) / "gallery_output")


def setup(app):
    """Set the gallery's output folder before sphinx-gallery runs the scripts."""
    app.connect("builder-inited", _gallery_output, priority=100)
