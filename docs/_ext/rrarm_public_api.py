"""Sphinx extension: every public name of ``rrarm.__all__`` is documented in the API reference.

A name the reference leaves out (a new class exported but never added to ``docs/reference/api.rst``) is a
warning, and the build (``-W``) fails on it, naming the name and the page to add it to.
"""

from sphinx.util import logging

LOGGER = logging.getLogger(__name__)
#: Names of ``__all__`` that are not API objects to document.
NOT_DOCUMENTED = {"__version__"}


def check_public_names(app, env):
    import rrarm

    documented = set(env.get_domain("py").objects)
    for name in sorted(set(rrarm.__all__) - NOT_DOCUMENTED):
        if f"rrarm.{name}" not in documented:
            LOGGER.warning(f"rrarm.{name} is in rrarm.__all__ but not in the API reference: "
                           f"add it to docs/reference/api.rst")  # fmt: skip


def setup(app):
    app.connect("env-check-consistency", check_public_names)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
