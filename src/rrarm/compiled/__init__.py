"""The compiled batch: many runs at once at the speed of compiled code.

The exercise's vectorized kernel (:mod:`.kernel`, four runs per instruction), the loop of every kind assembled
from the rows' scalar laws and references, four runs per instruction as well (:mod:`.lane_loop`,
:mod:`.row_kernel`, :mod:`.kernel_laws`, :mod:`.kernel_references`, the arm on scalars in :mod:`.kernel_arm`;
against walls :mod:`.contact_loop`, blocks of four whose runs take a step alone where it may hold a contact
event), the batch's packing and checks
(:mod:`.batch`), the folder of the assembled kernels (:mod:`.kernel_folder`) and the rates this machine reached
(:mod:`.throughput`). Importing it loads Numba; ``import rrarm`` does not.
"""

__all__ = []
