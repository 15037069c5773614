"""lbdem.argpack: the arguments of a kernel as one int64 table, rebuilt by a
trampoline as views of the same memory (same values, writes land in the
caller's arrays), checked against the spec, holding its arrays."""
import sys

import numba
import numpy as np
import pytest
from numba import njit

from lbdem import argpack as ap

SPEC = ("f8[:]", "i8[:,:]", "u1[:,:,:]", "i1[:]", "f8", "i8", "b1", "f8*16")


@njit
def _kernel(a, b, c, d, x, n, flag, par):
    """Writes into every array and returns what it read."""
    a[0] += x
    b[1, 2] = n
    c[1, 0, 1] = 7
    d[-1] = -3
    s = 0.0
    for v in par:
        s += v
    return a.sum(), b.sum(), c.sum(), d.sum(), flag, s, a.shape[0], b.shape[1], c.shape[2]


@njit
def _trampoline(t):
    return _kernel(ap.array1(t, 0, np.float64), ap.array2(t, 1, np.int64),
                   ap.array3(t, 2, np.uint8), ap.array1(t, 3, np.int8), ap.real(t, 4),
                   ap.integer(t, 5), ap.flag(t, 6), ap.tuple16(t, 7))


def _args():
    return (np.arange(5.0), np.arange(12).reshape(3, 4), np.zeros((2, 3, 4), np.uint8),
            np.ones(6, np.int8), 0.25, -9, True, tuple(float(i) for i in range(16)))


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="trampolines need compiled code; under NUMBA_DISABLE_JIT the kernels are called directly, which the other tests run")
def test_trampoline_sees_and_writes_the_callers_arrays():
    direct = _args()
    packed = _args()
    want = _kernel(*direct)
    pack = ap.ArgPack(SPEC, packed)
    got = _trampoline(pack.table)
    assert got == want
    for a, b in zip(direct[:4], packed[:4]):
        assert np.array_equal(a, b)       # the writes landed in the packed arrays
    assert packed[0][0] == 0.25 and packed[1][1, 2] == -9 and packed[2][1, 0, 1] == 7


def test_floats_and_ints_exactly():
    x = 0.1 + 0.2
    pack = ap.ArgPack(SPEC, _args()[:4] + (x, -(2 ** 62) + 1, False, _args()[7]))
    t = pack.table
    assert t.view(np.float64)[4 * ap.SLOTS] == x
    assert t[5 * ap.SLOTS] == -(2 ** 62) + 1 and t[6 * ap.SLOTS] == 0


def test_the_pack_holds_its_arrays():
    a = np.arange(5.0)
    before = sys.getrefcount(a)
    pack = ap.ArgPack(("f8[:]",), (a,))
    assert sys.getrefcount(a) > before
    del pack
    assert sys.getrefcount(a) == before


@pytest.mark.parametrize("k, bad, message", [
    (0, np.arange(5), "dtype int64"),
    (1, np.arange(12.0).reshape(3, 4), "dtype float64"),
    (1, np.arange(12), "1 dimensions"),
    (0, np.arange(10.0)[::2], "not C-contiguous"),
    (0, np.arange(5.0).reshape(1, 5).T.copy(order="F")[:, 0], None),
    (4, 1, "a float, got int"),
    (5, 2.0, "an int, got float"),
    (5, True, "an int, got bool"),
    (6, 1, "a bool, got int"),
    (7, (1.0,) * 15, "a tuple of 16 floats"),
    (0, [1.0, 2.0], "an array, got list"),
])
def test_refusals_name_the_argument(k, bad, message):
    args = list(_args())
    args[k] = bad
    if message is None:
        ap.ArgPack(SPEC, args)            # a contiguous 1-D view is accepted
        return
    with pytest.raises(TypeError, match=rf"argument {k} .*{message}"):
        ap.ArgPack(SPEC, args)


def test_readonly_and_unknown_codes_refused():
    a = np.arange(5.0)
    a.flags.writeable = False
    with pytest.raises(TypeError, match="writeable"):
        ap.ArgPack(("f8[:]",), (a,))
    with pytest.raises(ValueError, match="unknown spec 'f4\\[:\\]'"):
        ap.ArgPack(("f4[:]",), (np.zeros(2, np.float32),))
    with pytest.raises(TypeError, match="2 arguments for a spec of 1"):
        ap.ArgPack(("f8",), (1.0, 2.0))


def test_packed_call_without_jit(monkeypatch):
    args = _args()
    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)
    fn, a, keep = ap.packed_call(_trampoline, _kernel, SPEC, args)
    assert fn is _trampoline and a[0] is keep.table
    fn, a, keep = ap.packed_call(_trampoline, _kernel, SPEC, args, applies=False)
    assert fn is _kernel and a == args and keep is None
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    fn, a, keep = ap.packed_call(_trampoline, _kernel, SPEC, args)
    assert fn is _kernel and a == args and keep is None


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="trampolines need compiled code; under NUMBA_DISABLE_JIT the kernels are called directly, which the other tests run")
def test_set_replaces_a_scalar():
    pack = ap.ArgPack(SPEC, _args())
    pack.set(4, 1.5)
    pack.set(5, 42)
    pack.set(6, False)
    got = _trampoline(pack.table)
    want = _kernel(*(_args()[:4] + (1.5, 42, False, _args()[7])))
    assert got == want
    for k, bad in ((4, 1), (5, 2.0), (5, True), (6, 0), (0, 1.0)):
        with pytest.raises(TypeError, match=f"argument {k} "):
            pack.set(k, bad)
