"""Sphinx extension: read rrarm's docstrings as they are written for ``help()``.

The docstrings write a norm or a determinant between bars, |e| or |det J|, as the printed textbook does. In
reStructuredText ``|e|`` is a substitution reference and would fail the build, so the bars outside literals are
escaped before the docstring is parsed; the rendered page shows them as written.
"""

import re

#: A bar-delimited span that reStructuredText would read as a substitution: |e|, |det J(q)|, |tau_i|.
BARS = re.compile(r"(?<![\\|])\|(?=[^\s|])([^|`\n]*?[^\s|\\])\|(?!\|)")
#: Inline literals (``...``), left as they are.
LITERAL = re.compile(r"(``.+?``)")


def escape_bars(line: str) -> str:
    """``line`` with every |x| outside ``literals`` written \\|x\\|."""
    parts = LITERAL.split(line)
    return "".join(p if p.startswith("``") else BARS.sub(r"\\|\1\\|", p) for p in parts)


def process_docstring(app, what, name, obj, options, lines):
    lines[:] = [escape_bars(line) for line in lines]


def setup(app):
    app.connect("autodoc-process-docstring", process_docstring, priority=400)  # before numpydoc (500) reads it
    return {"parallel_read_safe": True, "parallel_write_safe": True}
