"""A coupling's per-step work run on one of the fluid sweep's threads.

Why: with two threads the fluid sweep of the DKT scene (200 x 800 cells) takes
0.4-0.45 ms and a coupling's two calls (geometry before the sweep, the mixed
collision and forces after it) 0.1-0.13 ms on one thread, with the other core
idle: 75-80 % of the pure-fluid rate (docs/performance.md, seventh round).
Neither call splits well over two threads at that size (a parallel region right
after the sweep costs 13.5 us against 6.3 us for a serial call). Running them
*beside* the sweep does: the AA pattern gives every cell its own nine slots, so
a coupling that reads and writes only the slots of cells in a block of rows can
work on that block while the other threads sweep the rest of the grid.

The protocol (the fluid side: ``lbm_d2q9`` ``co_schedule`` and its
``cosched_*`` kernels; the coupling side: ``imb``, ``mbb``, ``ib`` with
``plugins/coupling/common.py`` ``co_task``):

* the coupling compiles three task functions ``int64 f(int64 *table)`` (each a
  packed call, :mod:`lbdem.argpack`, made a C function by :func:`task_address`):
  ``rows`` writes the rows ``[lo, hi)`` that hold every cell the step will touch
  into the control array (0: go on; else: not this step); ``pre`` is its geometry
  step (a negative return: it could not be done in place, see below); ``post``
  its post-sweep call;
* the fluid kernel calls ``rows`` serially, then in one parallel region the last
  thread makes ``pre``, sweeps a block of ``L`` rows around ``[lo, hi)`` (bulk
  spans, with the cells ``pre`` asked it to leave out, and the special cells of
  those rows) and makes ``post``; the other threads sweep the rest of the rows.
  Each thread's time (cycle counter) sets ``L`` for the next step, so that the
  threads finish together;
* when ``rows`` refuses, the fluid makes its usual step and the coupling its usual
  calls; when ``pre`` fails, the block is left unswept, the coupling's general
  geometry path runs and the fluid then sweeps the block with all its threads;
  after two such steps in a row the fluid makes the next ``CO_RETRY_STEPS`` (50)
  the usual way (``co_schedule`` returns False).

A step made this way computes every cell exactly as the fluid's usual step and
the coupling's usual calls do, so the results are the same to the bit
(``tests/plugins/coupling/test_cpl_cosched.py``).

Control array ``ctl`` (int64), slots :data:`THREADS` ... :data:`CYCLES` below.
Task array (int64): the addresses ``rows_fn, rows_table, pre_fn, pre_table[parity 0],
pre_table[1], post_fn, post_table[0], post_table[1]`` (:data:`TASK_SLOTS`).
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

#: control slots: the number of work items (= threads, >= 2)
THREADS = 0
#: rows swept by the task's thread (adapted from step to step)
ROWS = 1
#: the rows [LO, HI) ``rows`` wrote
LO, HI = 2, 3
#: first row of the task thread's block, and its length, as used in the last step
FIRST, BLOCK = 4, 5
#: return values of ``pre`` and ``post``; RAN = 1 when ``post`` ran in the step
PRE, POST, RAN = 6, 7, 8
#: 1 when the cells ``pre`` left out lie outside the block (an internal error)
ERROR = 9
#: steps made co-scheduled, refused by ``rows``, whose ``pre`` failed, and
#: offered while the fluid waits after a refusal or failure (counters, for the
#: report and the tests)
DONE, REFUSED, FAILED, WAITED = 10, 11, 12, 13
#: cycles of each work item in the last step: CYCLES + item
CYCLES = 14

#: slots of the task array
TASK_SLOTS = 8

#: kernel return codes: done; ``rows`` refused (nothing swept); ``pre`` failed
#: (the block left unswept); the left-out cells outside the block
DONE_CODE, REFUSED_CODE, PRE_FAILED_CODE, ERROR_CODE = 0, 1, 2, 3

#: the C signature of a task function
TASK_SIGNATURE = types.int64(types.CPointer(types.int64))

_COMPILED: dict = {}


def control(threads: int) -> np.ndarray:
    """A control array for ``threads`` work items; the task thread starts with an
    even share of the rows (``ROWS = 0``: the kernel takes ``ny / threads``)."""
    if threads < 2:
        raise ValueError("a co-scheduled step needs at least two threads")
    ctl = np.zeros(CYCLES + threads, np.int64)
    ctl[THREADS] = threads
    return ctl


def task_address(fn) -> int:
    """The address of ``fn(p)`` (``p``: ``int64 *``, the packed table) compiled as
    a C function ``int64 fn(int64 *)`` by ``numba.cfunc`` with ``cache=True``.
    Compiled (or loaded from numba's cache) on the first request, not at import:
    scenes that never co-schedule never compile it."""
    c = _COMPILED.get(fn)
    if c is None:
        c = _COMPILED[fn] = cfunc(TASK_SIGNATURE, cache=True, nopython=True)(fn)
    return c.address


def task_array(rows, pre, post) -> np.ndarray:
    """The task array from ``(function address, table)`` of ``rows`` and from a
    function address and the two parities' tables of ``pre`` and ``post``:
    ``rows = (fn, table)``, ``pre = (fn, table0, table1)``, ``post`` likewise.
    The tables must outlive the array (the caller keeps their packs)."""
    def at(t):
        return t.__array_interface__["data"][0]
    return np.array([rows[0], at(rows[1]), pre[0], at(pre[1]), at(pre[2]),
                     post[0], at(post[1]), at(post[2])], np.int64)


# -- numba side -----------------------------------------------------------------
@intrinsic
def call_task(typingctx, fn_address, table_address, shared):
    """``fn(table)`` for a task function's address and a table's address (both
    int64): a plain C call from inside a kernel, parallel region included.

    ``shared``: a tuple of the arrays the task may read or write that the caller
    also uses. Their data pointers are passed to the call as extra arguments,
    which the task ignores (the C calling conventions of x86-64 and AArch64 let
    a caller pass more arguments than the callee reads). Why: numba marks a
    parallel region's array arguments ``noalias`` when it finds no aliases among
    them; LLVM then takes a call that is not given a pointer to leave that
    memory untouched, and may load it before the call (seen: the fluid read the
    skip buffers a task had just written, from before the call)."""
    if not (isinstance(fn_address, types.Integer) and isinstance(table_address, types.Integer)
            and isinstance(shared, types.BaseTuple)
            and all(isinstance(t, types.Array) for t in shared)):
        return None

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        arrays = cgutils.unpack_tuple(builder, args[2], len(shared))
        ptrs = [builder.bitcast(context.make_array(t)(context, builder, a).data,
                                cgutils.voidptr_t) for t, a in zip(shared, arrays)]
        fnty = ir.FunctionType(i64, [i64.as_pointer()] + [cgutils.voidptr_t] * len(ptrs))
        fp = builder.inttoptr(args[0], fnty.as_pointer())
        tp = builder.inttoptr(args[1], i64.as_pointer())
        return builder.call(fp, [tp] + ptrs)
    return types.int64(fn_address, table_address, shared), codegen


@intrinsic
def cycle_counter(typingctx):
    """The processor's cycle counter (LLVM ``readcyclecounter``: ``rdtsc`` on x86,
    0 where the target has none): the work items' times for the balance."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])
    return types.int64(), codegen
