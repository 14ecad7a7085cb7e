"""Sphinx configuration of the API reference (``sphinx-build -W docs/api BUILD``).

The reference is built from the docstrings (autodoc, numpydoc sections read by napoleon); the
checkout itself is put on the path, so the build documents this tree, installed or not.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from spheroid.results.provenance import package_version  # noqa: E402

project = "sizecontrol"
author = "the sizecontrol authors"
release = version = package_version()
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the docstrings say the types; the signatures stay short
default_role = "literal"  # `name` in a docstring is code, as in the project's error messages
html_theme = "alabaster"
exclude_patterns = ["_build"]
napoleon_use_ivar = True  # "Attributes" sections as fields, not as entries autodoc makes too
