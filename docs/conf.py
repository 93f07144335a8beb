"""Sphinx configuration of rrarm's manual: ``make docs`` builds it into docs/_build/html, every warning an error.

Offline by design: no intersphinx inventories, no MathJax (the pages write their equations in plain text, as the
code's docstrings do), no web fonts; ``docs/tests/test_site.py`` checks the built pages fetch nothing remote.
"""

import dataclasses
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import rrarm  # noqa: E402  (after the path so that the extension below finds the package's rows)

project = "rrarm"
author = "The rrarm developers"
copyright = "2026, The rrarm developers"
release = version = rrarm.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "rrarm_generated",  # docs/_ext: the format reference and the commands' --help, written from the code
    "rrarm_public_api",  # docs/_ext: a name of rrarm.__all__ the reference leaves out is an error
    "rrarm_docstrings",  # docs/_ext: the docstrings' |e| and |det J| read as bars, not substitutions
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# The pages write derivatives with primes (e'', q'): typographic quotes would turn them into closing quotes.
smartquotes = False
# reference/_generated: files the reference pages include (written by rrarm_generated), not pages of their own.
exclude_patterns = ["_build", "tests", "gallery", "reference/_generated", "auto_examples/*.ipynb", "auto_examples/*.py"]
# A reference to a name the manual does not document is an error, as a broken link is.
nitpicky = True
# The reference documents the public API (rrarm.__all__); a docstring naming an internal module or function
# (rrarm.sim.limits, rrarm.studies.batch_runs.batch_spec) points the next engineer at the source and renders as code.
nitpick_ignore_regex = [(r"py:(mod|func|class|data|attr|meth)", r"rrarm\.(analysis|app|cli|compiled|config|control|grading|io|kinds|model|sim|studies|viz)(\..+)?")]
# The spec copy and the guides link to repository files (scenarios/, examples/) by relative path: those are
# links into the checkout, not pages of the site.
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# numpydoc: the docstrings follow its sections; the checks below make a public function or class without a
# docstring, or with a parameter left undocumented, a build error.
numpydoc_show_class_members = False
numpydoc_validation_checks = {"GL08", "PR01", "PR02"}
# A dataclass documents its fields under Attributes (what users read off the object), not Parameters.
numpydoc_validation_exclude = {rf"^rrarm\.{name}$" for name in rrarm.__all__
                               if dataclasses.is_dataclass(getattr(rrarm, name, None))}
numpydoc_xref_param_type = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types, with shapes and units

sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
    "matplotlib_animations": False,
    "show_memory": False,
    # Its computation-times page loads Bootstrap and DataTables from CDNs: the manual loads nothing remote.
    "write_computation_times": False,
    "show_signature": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
}

html_theme = "alabaster"
html_title = f"rrarm {release}"
html_static_path = ["_static"]  # custom.css: alabaster loads it after its own
html_theme_options = {
    "description": "a planar two-link arm: modelled, controlled, simulated, verified",
    "fixed_sidebar": True,
    "sidebar_width": "250px",
    "page_width": "1240px",
    "show_powered_by": False,
    "font_family": "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif",
    "head_font_family": "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif",
}
html_sidebars = {"**": ["about.html", "searchfield.html", "navigation.html", "relations.html"]}
html_show_sourcelink = False
