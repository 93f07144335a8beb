"""Everything rrarm writes: run folders (all or nothing), documents, HTML reports and the explorer page.

Imports every layer below it; only :mod:`rrarm.cli` stands above.
"""

__all__: list[str] = []
