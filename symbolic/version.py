"""The version of ``sizecontrol``: one definition, read by the build (``pyproject.toml``,
``[tool.setuptools.dynamic]``) and by every output's provenance
(:func:`spheroid.results.provenance.package_version`) without a metadata lookup."""

__version__ = "0.1.0"
