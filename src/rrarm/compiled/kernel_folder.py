"""Where the compiled batch keeps what it writes: the assembled kernels, their compiled cache, the measured rates.

The folder is rrarm's cache folder (:mod:`rrarm.sim.cache_folder`), which the rates every long command measures
(:mod:`rrarm.sim.measured_rates`) share.
"""

from __future__ import annotations

from ..sim.cache_folder import KERNEL_DIRECTORY_VARIABLE, kernel_directory, replace_file

__all__ = ["kernel_directory", "replace_file", "KERNEL_DIRECTORY_VARIABLE"]
