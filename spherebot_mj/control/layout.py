"""Where the compiled callback finds its fields in MuJoCo's ``mjModel`` and ``mjData``.

The layout is *derived*, not probed: ``mujoco.introspect`` describes every struct field
with its type and array extents, from which :func:`structure` builds a
``ctypes.Structure`` (C's own alignment rules), so each field's byte offset is
``Structure.field.offset`` and no read goes past ``ctypes.sizeof`` of the struct. The
offsets are then cross-checked on a live model and data against the addresses numpy sees
for the same arrays (:func:`check`); any disagreement (a MuJoCo built differently from
its description) raises :class:`~spherebot_mj.errors.CallbackError`, and the callers
fall back to the Python callback.
"""

from __future__ import annotations

import ctypes
import functools
from typing import Any

from mujoco.introspect import structs

from ..errors import CallbackError

_SCALARS: dict[str, Any] = {
    "int": ctypes.c_int, "unsigned int": ctypes.c_uint, "float": ctypes.c_float,
    "double": ctypes.c_double, "mjtNum": ctypes.c_double, "mjtByte": ctypes.c_ubyte,
    "mjtBool": ctypes.c_bool, "char": ctypes.c_char, "mjtSize": ctypes.c_int64,
    "size_t": ctypes.c_size_t, "uint64_t": ctypes.c_uint64, "int64_t": ctypes.c_int64,
    "uintptr_t": ctypes.c_size_t,
}
# what the callback reads: mjData pointers, and mjModel sizes and pointers
DATA_FIELDS = ("qpos", "qvel", "ctrl", "qacc_warmstart", "userdata", "time")
DATA_POINTERS = DATA_FIELDS[:-1]  # ``time`` is a double in the struct itself
MODEL_FIELDS = ("nq", "nv", "nu", "nnumeric", "nnumericdata", "nuserdata", "numeric_data")


def pointer_of(kind: Any) -> Any:
    """A numba intrinsic that reads an address (``uint64``) as a ``CPointer(kind)``, for the
    compiled code that reaches MuJoCo's arrays through the offsets above (numba imported here,
    on first use)."""
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def as_pointer(typingctx, address):  # type: ignore[no-untyped-def]
        sig = types.CPointer(kind)(types.uint64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(kind)))

        return sig, codegen

    return as_pointer


def _ctype(t: Any, where: str) -> Any:
    kind = type(t).__name__
    if kind == "PointerType":
        return ctypes.c_void_p
    if kind == "ArrayType":
        out = _ctype(t.inner_type, where)
        for n in reversed(t.extents):
            out = out * n
        return out
    if kind == "AnonymousStructDecl":
        return _build(f"{where}_anon", t.fields)
    if kind == "ValueType":
        if t.name in _SCALARS:
            return _SCALARS[t.name]
        if t.name in structs.STRUCTS:
            return structure(t.name)
        if t.name.startswith("mjt"):  # an enum-typed field: C enums are ints here
            return ctypes.c_int
    raise CallbackError(f"cannot lay out {where}: unknown field type {t!r} in mujoco.introspect")


def _build(name: str, fields: Any) -> Any:
    members = [(f.name, _ctype(f.type, f"{name}.{f.name}")) for f in fields]
    return type(name, (ctypes.Structure,), {"_fields_": members})


@functools.cache
def structure(name: str) -> Any:
    """A ``ctypes.Structure`` of MuJoCo's struct ``name``, from its introspect description."""
    return _build(name, structs.STRUCTS[name].fields)


def offsets(name: str, fields: tuple[str, ...]) -> dict[str, int]:
    """Byte offsets of ``fields`` in struct ``name``; each is 8-aligned and within the struct."""
    st = structure(name)
    out = {f: getattr(st, f).offset for f in fields}
    size = ctypes.sizeof(st)
    for f, off in out.items():
        if off % 8 or off + 8 > size:
            raise CallbackError(f"{name}.{f} at byte {off} of {size}: not where the callback can read it")
    return out


def words(address: int, offsets_: dict[str, int], size: int) -> dict[str, int]:
    """The 8-byte words at ``offsets_`` of the struct at ``address`` (reads stay below ``size``)."""
    n = size // 8
    raw = (ctypes.c_uint64 * n).from_address(address)
    return {f: int(raw[off // 8]) for f, off in offsets_.items()}


def check(model: Any, data: Any = None) -> None:
    """Raise CallbackError unless the derived offsets hold, in this model and data, the
    very pointers and sizes that numpy sees."""
    m_off = offsets("mjModel", MODEL_FIELDS)
    got = words(model._address, m_off, ctypes.sizeof(structure("mjModel")))
    want = {"nq": model.nq, "nv": model.nv, "nu": model.nu, "nnumeric": model.nnumeric,
            "nnumericdata": len(model.numeric_data), "nuserdata": model.nuserdata,
            "numeric_data": model.numeric_data.ctypes.data}
    no_numeric = want["nnumeric"] == 0  # numeric_data is then NULL, which numpy does not show
    bad = [f for f in MODEL_FIELDS if got[f] != want[f] and not (f == "numeric_data" and no_numeric)]
    if data is not None:
        d_off = offsets("mjData", DATA_FIELDS)
        dgot = words(data._address, d_off, ctypes.sizeof(structure("mjData")))
        bad += [f for f in DATA_POINTERS if dgot[f] != getattr(data, f).ctypes.data]
        if ctypes.c_uint64(dgot["time"]).value != ctypes.c_uint64.from_buffer_copy(
                ctypes.c_double(data.time)).value:
            bad.append("time")
    if bad:
        raise CallbackError("this MuJoCo's struct layout is not what mujoco.introspect describes "
                            f"(fields {', '.join(bad)} are elsewhere)")
