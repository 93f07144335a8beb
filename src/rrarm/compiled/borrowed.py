"""A compiled loop's working arrays without reference counts: views of an array that Numba does not count.

Numba counts the references to every array it passes around, with an atomic add and subtract, and inlining a
function copies its array arguments, so the loop of every kind took and dropped about twenty references at
every RK4 stage: measured with ``perf``, more than half its time on one thread was those two atomic
instructions. A view made by :func:`borrowed` points at the same memory with no count of its own (Numba skips a
view whose counter is null), so taking and dropping it costs a comparison. The array it views must outlive
it: the loop borrows only the arrays it allocated itself, for the run it is working on.

Without Numba (or with NUMBA_DISABLE_JIT=1) :func:`borrowed` returns the array itself.
"""

from __future__ import annotations

from ..sim.jit import COMPILING

__all__ = ["borrowed", "borrowed_row"]


def borrowed(a):
    """``a`` itself, in plain Python; compiled, a view of the 1-D float array ``a`` with no reference count.

    Parameters
    ----------
    a : ndarray, shape (n,), float64, contiguous

    Returns
    -------
    ndarray, shape (n,)
        The same memory; it must not outlive ``a``.
    """
    return a


def borrowed_row(a, i):
    """Row ``i`` of the 2-D float array ``a`` as :func:`borrowed` views it (in plain Python, ``a[i]``).

    Parameters
    ----------
    a : ndarray, shape (m, n), float64, C-contiguous
    i : int
        0 <= i < m (not checked: a view past the end reads other memory).

    Returns
    -------
    ndarray, shape (n,)
        The same memory; it must not outlive ``a``.
    """
    return a[i]


if COMPILING:
    import numpy as np
    from numba import carray, types
    from numba.extending import intrinsic, overload

    @intrinsic
    def _pointer(typingctx, address):
        """The integer ``address`` as a ``double *``."""
        signature = types.CPointer(types.float64)(types.uintp)

        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], context.get_value_type(sig.return_type))

        return signature, codegen

    @overload(borrowed, inline="always")
    def _borrowed(a):
        def view(a):
            return carray(_pointer(a.ctypes.data), a.size)

        return view

    @overload(borrowed_row, inline="always")
    def _borrowed_row(a, i):
        def view(a, i):
            width = a.shape[1]
            # The offset as an unsigned integer: uintp + int64 would be a float in Numba's typing.
            return carray(_pointer(a.ctypes.data + np.uintp(i * width * 8)), width)

        return view
