"""MuJoCo's C functions called from numba-compiled code: their addresses in the MuJoCo library
this process loaded (and libm's ``pow``, as Python's float power calls it), and the numba
intrinsic that calls a ``void f(const mjModel*, mjData*)`` at such an address. The compiled
loops take the addresses as arguments, so nothing process-specific is in numba's cached code."""

from __future__ import annotations

import ctypes
import os
from typing import Any

import mujoco


def addresses(*names: str) -> tuple[int, ...]:
    """The addresses of MuJoCo's C functions ``names`` (e.g. ``mj_forward``) in the library loaded."""
    where = os.path.dirname(mujoco.__file__)
    name = next(f for f in sorted(os.listdir(where)) if f.startswith("libmujoco.so"))
    lib = ctypes.CDLL(os.path.join(where, name))
    return tuple(int(ctypes.cast(getattr(lib, f), ctypes.c_void_p).value or 0) for f in names)


def model_data_call() -> Any:
    """A numba intrinsic ``call(fn, m, d)``: the C function at address ``fn`` of MuJoCo's
    ``void f(const mjModel*, mjData*)`` kind (``mj_forward``, ``mj_step``) on the model and
    data at addresses ``m`` and ``d`` (numba imported here, on first use)."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def call(typingctx, fn, m, d):  # type: ignore[no-untyped-def]
        sig = types.void(types.uint64, types.uint64, types.uint64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            ptr = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], ptr), builder.inttoptr(args[2], ptr)])
            return context.get_dummy_value()

        return sig, codegen

    return call


def pow_address() -> int:
    """libm's ``pow``, as Python's float power calls it."""
    return int(ctypes.cast(ctypes.CDLL(None).pow, ctypes.c_void_p).value or 0)


__all__ = ["addresses", "model_data_call", "pow_address"]
