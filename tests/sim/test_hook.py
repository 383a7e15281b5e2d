"""MuJoCo's process-global callback slots (sim/hook.py): a shared slot is installed by the first
block, removed by the last, never taken from other code, and its callback made once."""

from __future__ import annotations

import threading
import time

import mujoco
import numba
import pytest

from spherebot_mj.sim.hook import shared_hook

SIG = numba.types.void(numba.types.voidptr, numba.types.voidptr, numba.types.int32)


@numba.cfunc(SIG)
def _ours(m, d, stage):
    pass


@numba.cfunc(SIG)
def _theirs(m, d, stage):
    pass


@pytest.fixture
def slot():
    assert mujoco.get_mjcb_sensor() is None
    yield "mjcb_sensor"
    mujoco.set_mjcb_sensor(None)


def test_blocks_share_the_slot_and_the_last_one_out_removes_it(slot):
    made = []

    def ours():
        made.append(1)
        return _ours.ctypes

    with shared_hook(slot, ours) as a:
        with shared_hook(slot, ours) as b:
            assert a and b and mujoco.get_mjcb_sensor() is not None
        assert mujoco.get_mjcb_sensor() is not None  # one block still holds it
    assert mujoco.get_mjcb_sensor() is None and len(made) >= 1


def test_a_slot_held_or_taken_by_other_code_is_left_to_it(slot):
    mujoco.set_mjcb_sensor(_theirs.ctypes)
    with shared_hook(slot, lambda: _ours.ctypes) as got:
        assert not got
    assert mujoco.get_mjcb_sensor() is not None  # theirs, still
    mujoco.set_mjcb_sensor(None)
    with shared_hook(slot, lambda: _ours.ctypes) as first:
        assert first
        mujoco.set_mjcb_sensor(_theirs.ctypes)  # other code replaces it meanwhile
        with shared_hook(slot, lambda: _ours.ctypes) as second:
            assert not second  # not told it holds a slot that runs another's callback
    assert mujoco.get_mjcb_sensor() is not None  # theirs is not removed by our last exit


def test_threads_that_enter_at_once_get_one_callback(slot):
    """The callback is made under the slot's lock: threads entering together make it once, and
    the slot is empty when all have left."""
    made = []

    def slow():
        if not made:
            time.sleep(0.05)  # a first compile, long enough for the others to arrive
            made.append(_ours.ctypes)
        return made[0]

    entered = []
    barrier = threading.Barrier(4)

    def enter():
        barrier.wait()
        with shared_hook(slot, slow) as got:
            entered.append(got)
            time.sleep(0.02)

    threads = [threading.Thread(target=enter) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert entered == [True] * 4 and len(made) == 1
    assert mujoco.get_mjcb_sensor() is None
