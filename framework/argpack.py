"""Many arrays into one numba call: the arguments as one int64 table.

Why: a call from Python into a numba kernel unboxes every argument. For an
array that is a type fingerprint, a MemInfo allocated and freed, and reference
counts, over three or four Python objects (the array, its shape and strides,
its dtype); for a scalar, a type look-up and a conversion. On hot caches that
is about 0.07 us per array; right after a fluid sweep has pushed those objects
out of the 2 MB L2 it is 0.25-0.5 us. The couplings call a kernel with 30 to
45 arguments twice a step, one of them right after the sweep: measured on the
DKT scene (200 x 800), 13.9 and 12.7 us per call, against 2.7 and 2.2 us on hot
caches (``docs/performance.md``, seventh round).

:class:`ArgPack` writes the arguments once into an int64 table: for argument
``k``, slots ``4k .. 4k + 3`` hold an array's address and up to three
dimensions, or a scalar (an int, a bool as 0/1, a float by its bits). A
*trampoline* kernel takes the table, rebuilds each array as a view of the same
memory (:func:`array1`, :func:`array2`, :func:`array3`, through
``numba.carray``) and each scalar (:func:`real`, :func:`integer`,
:func:`flag`, :func:`tuple16`), and calls the kernel with them: the kernel gets
the same types as from a direct call, so it is the same compiled code with the
same results. One array is unboxed per call instead of 30.

Safety: the pack holds a reference to every array it points to, so the memory
the table addresses lives as long as the pack (keep the pack, not only its
table). Like a prebuilt argument tuple, a pack is stale once an argument is
replaced by a new array: rebuild it then. Arrays must be C-contiguous, aligned
and writeable, with the dtype and number of dimensions the spec declares
(checked here: :class:`ArgPack` raises ``TypeError`` naming the argument).

Under ``NUMBA_DISABLE_JIT=1`` (kernels run as Python) there is no trampoline:
:func:`packed_call` then hands back the kernel with its plain arguments.

Spec codes (one per argument): ``"f8[:]"``, ``"i8[:,:]"``, ``"u1[:,:,:]"``...
(dtype ``f8``, ``i8``, ``i4``, ``i1``, ``u1``; one ``:`` per dimension, at most three),
``"f8"``, ``"i8"``, ``"b1"`` (scalars), ``"f8*16"`` (a tuple of 16 floats,
stored as an array of the pack).
"""
from __future__ import annotations

import numba
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

#: slots of the table per argument
SLOTS = 4
#: the dtypes a spec may name
DTYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64), "i4": np.dtype(np.int32),
          "i1": np.dtype(np.int8), "u1": np.dtype(np.uint8)}


def enabled() -> bool:
    """Trampolines need compiled code (not under ``NUMBA_DISABLE_JIT``)."""
    return not numba.config.DISABLE_JIT


class ArgPack:
    """The arguments ``args`` of a kernel, checked against ``spec``, as the int64
    array ``table`` (see the module docstring). Keeps every array it addresses."""

    def __init__(self, spec, args):
        spec = tuple(spec)
        args = tuple(args)
        if len(spec) != len(args):
            raise TypeError(f"ArgPack: {len(args)} arguments for a spec of {len(spec)}")
        table = np.zeros(SLOTS * max(1, len(args)), np.int64)
        reals = table.view(np.float64)
        keep = []
        for k, (code, a) in enumerate(zip(spec, args)):
            s = SLOTS * k
            if code.endswith("]"):
                name, dims = code[:2], code[2:]
                ndim = dims.count(":")
                if name not in DTYPES or dims != "[" + ",".join([":"] * ndim) + "]" or ndim > 3:
                    raise ValueError(f"ArgPack: argument {k}: unknown spec {code!r}")
                self._check_array(k, code, a, DTYPES[name], ndim)
                table[s] = a.__array_interface__["data"][0]
                table[s + 1:s + 1 + ndim] = a.shape
                keep.append(a)
            elif code == "f8*16":
                if not isinstance(a, tuple) or len(a) != 16:
                    raise TypeError(f"ArgPack: argument {k} ({code}): a tuple of 16 floats, "
                                    f"got {type(a).__name__}")
                arr = np.array(a, np.float64)
                table[s] = arr.__array_interface__["data"][0]
                table[s + 1] = 16
                keep.append(arr)
            elif code == "f8":
                if not isinstance(a, (float, np.floating)):
                    raise TypeError(f"ArgPack: argument {k} (f8): a float, got "
                                    f"{type(a).__name__}")
                reals[s] = float(a)
            elif code == "i8":
                if isinstance(a, (bool, np.bool_)) or not isinstance(a, (int, np.integer)):
                    raise TypeError(f"ArgPack: argument {k} (i8): an int, got "
                                    f"{type(a).__name__}")
                table[s] = int(a)
            elif code == "b1":
                if not isinstance(a, (bool, np.bool_)):
                    raise TypeError(f"ArgPack: argument {k} (b1): a bool, got "
                                    f"{type(a).__name__}")
                table[s] = 1 if a else 0
            else:
                raise ValueError(f"ArgPack: argument {k}: unknown spec {code!r}")
        self.spec = spec
        self.args = args
        self.table = table
        self._reals = reals
        self._keep = tuple(keep)

    def set(self, k, value) -> None:
        """Replace scalar argument ``k`` (a count that changes from call to call),
        checked against its spec code as the constructor checks it."""
        code = self.spec[k]
        s = SLOTS * k
        is_bool = isinstance(value, (bool, np.bool_))
        if code == "i8" and isinstance(value, (int, np.integer)) and not is_bool:
            self.table[s] = value
        elif code == "b1" and is_bool:
            self.table[s] = 1 if value else 0
        elif code == "f8" and isinstance(value, (float, np.floating)):
            self._reals[s] = value
        else:
            raise TypeError(f"ArgPack.set: argument {k} ({code}): got {type(value).__name__}")

    @staticmethod
    def _check_array(k, code, a, dtype, ndim):
        if not isinstance(a, np.ndarray):
            raise TypeError(f"ArgPack: argument {k} ({code}): an array, got {type(a).__name__}")
        bad = []
        if a.dtype != dtype:
            bad.append(f"dtype {a.dtype}")
        if a.ndim != ndim:
            bad.append(f"{a.ndim} dimensions")
        f = a.flags
        if not (f.c_contiguous and f.aligned and f.writeable):
            bad.append("not C-contiguous, aligned and writeable")
        if bad:
            raise TypeError(f"ArgPack: argument {k} ({code}): " + ", ".join(bad))


def packed_call(trampoline, kernel, spec, args, applies=True):
    """``(function, arguments, keep)`` for a call ``function(*arguments)``: the
    trampoline with the pack's table, or, where trampolines do not apply
    (``NUMBA_DISABLE_JIT``, or ``applies`` false: the caller's arrays are not of
    the spec's types, e.g. a float32 fluid), the kernel with ``args``. ``keep``
    (the pack) must be held as long as the call may be made."""
    if not (applies and enabled()):
        return kernel, tuple(args), None
    pack = ArgPack(spec, args)
    return trampoline, (pack.table,), pack


# -- the trampolines' side (numba) ------------------------------------------------
@intrinsic
def _pointer(typingctx, address):
    """An integer address as a ``void *`` (for ``numba.carray``)."""
    if not isinstance(address, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@njit(cache=True, inline="always")
def array1(t, k, dtype):
    """Argument ``k`` of the table ``t``: a 1-D array of ``dtype``."""
    s = SLOTS * k
    return numba.carray(_pointer(t[s]), (t[s + 1],), dtype)


@njit(cache=True, inline="always")
def array2(t, k, dtype):
    """Argument ``k``: a 2-D C-contiguous array of ``dtype``."""
    s = SLOTS * k
    return numba.carray(_pointer(t[s]), (t[s + 1], t[s + 2]), dtype)


@njit(cache=True, inline="always")
def array3(t, k, dtype):
    """Argument ``k``: a 3-D C-contiguous array of ``dtype``."""
    s = SLOTS * k
    return numba.carray(_pointer(t[s]), (t[s + 1], t[s + 2], t[s + 3]), dtype)


@njit(cache=True, inline="always")
def real(t, k):
    """Argument ``k``: a float."""
    return t.view(np.float64)[SLOTS * k]


@njit(cache=True, inline="always")
def integer(t, k):
    """Argument ``k``: an int."""
    return t[SLOTS * k]


@njit(cache=True, inline="always")
def flag(t, k):
    """Argument ``k``: a bool."""
    return t[SLOTS * k] != 0


@njit(cache=True, inline="always")
def tuple16(t, k):
    """Argument ``k``: a tuple of 16 floats (``"f8*16"``)."""
    a = array1(t, k, np.float64)
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12],
            a[13], a[14], a[15])
