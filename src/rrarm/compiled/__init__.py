"""The compiled batch: many runs at once at the speed of compiled code.

The exercise's vectorized kernel (:mod:`.kernel`, four runs per instruction), the loop of every kind assembled
from the rows' scalar laws and references (:mod:`.row_loop`, :mod:`.row_kernel`, :mod:`.kernel_laws`,
:mod:`.kernel_references`, the arm on scalars in :mod:`.kernel_arm`), the batch's packing and checks
(:mod:`.batch`), the folder of the assembled kernels (:mod:`.kernel_folder`) and the rates this machine reached
(:mod:`.throughput`). Importing it loads Numba; ``import rrarm`` does not.
"""

__all__ = []
