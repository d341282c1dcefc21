"""Array views without a reference count, for the compiled kernel's inner calls.

numba passes every array to a compiled helper with its reference count incremented and
decremented around the call: one atomic instruction each (``lock inc``/``lock dec``). The kernel
calls its helpers with six arrays each, several times per sub-step, and the atomics took half of
its time (measured with ``perf``: 25 us per vehicle and control period, 8.5 us without them).
A borrowed view has the same data, shape and strides but no ``meminfo``, so numba skips the
counting, as it does for the arrays inside a ``prange`` loop body.

A borrowed view must not outlive the array it was taken from; the kernel's entry points take
them from their own arguments and drop them before returning.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array


@intrinsic
def _borrowed(typingctx: Any, arr: Any) -> Any:
    """``arr`` itself, as a view that numba does not reference-count (inside ``@njit`` code only)."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        src = context.make_array(arr)(context, builder, value=args[0])
        view = context.make_array(arr)(context, builder)
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        view.nitems = src.nitems
        view.itemsize = src.itemsize
        view.data = src.data
        view.shape = src.shape
        view.strides = src.strides
        return view._getvalue()

    return arr(arr), codegen


#: called as ``borrowed(array)`` in compiled code (numba passes its typing context itself)
borrowed = cast("Callable[[Any], Any]", _borrowed)


@intrinsic
def _borrowed_slice(typingctx: Any, arr: Any, start: Any, stop: Any) -> Any:
    """``arr[start:stop]`` of a 1-D array, as a view without a reference count (inside ``@njit`` code only)."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        src = context.make_array(arr)(context, builder, value=args[0])
        view = context.make_array(signature.return_type)(context, builder)
        lo, hi = args[1], args[2]
        populate_array(view, data=builder.gep(src.data, [lo]), shape=cgutils.pack_array(builder, [builder.sub(hi, lo)]),
                       strides=src.strides, itemsize=src.itemsize, meminfo=None)
        return view._getvalue()

    return arr(arr, types.intp, types.intp), codegen


#: called as ``borrowed_slice(array, start, stop)`` in compiled code: what ``borrowed(array[start:stop])`` would
#: be, without the slice's reference count, so that functions compiled without reference counting
#: (``tcenv.physics.jit.jitable``) may take a table out of the packed array
borrowed_slice = cast("Callable[[Any, int, int], Any]", _borrowed_slice)
