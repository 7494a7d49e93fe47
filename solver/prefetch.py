"""A software prefetch for numba kernels (LLVM's ``llvm.prefetch`` intrinsic).

numba exposes no prefetch instruction. The fluid step streams 19 population rows per column
from as many places in memory, more streams than the hardware prefetcher follows, so it asks
for the next column's rows while it works on this one (``fluid._fused_step``). A prefetch is
only a hint: it never faults, changes no value, and a kernel gives bitwise the same result
with or without it.
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

CACHE_LINE_BYTES = 64


@intrinsic
def prefetch_read(typingctx, array, index):
    """Hint that ``array[index]`` (``index`` a tuple, one int per dimension, in range) will
    be read soon: the line goes to every cache level (locality 3, data cache)."""
    if not isinstance(array, types.Array) or not isinstance(index, types.BaseTuple):
        return None
    if len(index) != array.ndim or not all(isinstance(t, types.Integer) for t in index):
        return None

    def codegen(context, builder, signature, args):
        array_type, index_type = signature.args
        ary = context.make_array(array_type)(context, builder, args[0])
        indices = cgutils.unpack_tuple(builder, args[1], len(index_type))
        indices = [context.cast(builder, v, t, types.intp) for v, t in zip(indices, index_type)]
        pointer = cgutils.get_item_pointer2(
            context, builder, data=ary.data,
            shape=cgutils.unpack_tuple(builder, ary.shape, array_type.ndim),
            strides=cgutils.unpack_tuple(builder, ary.strides, array_type.ndim),
            layout=array_type.layout, inds=indices, wraparound=False, boundscheck=False)
        i32 = ir.IntType(32)
        if getattr(pointer.type, "is_opaque", False):  # LLVM with opaque pointers
            name, pointer_type = "llvm.prefetch.p0", pointer.type
        else:
            pointer_type = ir.IntType(8).as_pointer()
            pointer = builder.bitcast(pointer, pointer_type)
            name = "llvm.prefetch.p0i8"
        function = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [pointer_type, i32, i32, i32]), name)
        # (address, 0 = read, locality 3 = keep in all levels, 1 = data cache)
        builder.call(function, [pointer, ir.Constant(i32, 0), ir.Constant(i32, 3),
                                ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return types.void(array, index), codegen
