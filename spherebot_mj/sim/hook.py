"""The process-global ``mjcb_control`` hook, held by one simulation at a time.

``mjcb_control`` is one slot per process, and while a Python callback sits in it every
model compile in the process fails. :func:`control_hook` installs a callback (Python
or a C function pointer) for a ``with`` block under a lock, always removes it (also
when the controller raises), and optionally routes MuJoCo's warnings into a list.
Used by the single-run loop (:mod:`.closed_loop`) and the batched engine (:mod:`.engine`).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import Any

import mujoco

from ..errors import CallbackError

_HOOK_LOCK = threading.Lock()


@contextlib.contextmanager
def control_hook(
    callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | Any, *, capture_warnings: bool = True,
    wait: bool = False,
) -> Iterator[list[str]]:
    """Install ``callback`` (a Python callable or a C function pointer) as ``mjcb_control``
    for the ``with`` block, then remove it.

    With ``capture_warnings``, also routes MuJoCo's warning messages (which it otherwise
    prints to stderr) into the list this yields, and restores the previous handler
    afterwards (``mujoco.batch`` needs it off: its threads must not call Python).
    Raises CallbackError if another simulation in this process holds the hook, or,
    with ``wait``, waits for it (the sweep engine: chunks of one process run in turn).
    """
    if not _HOOK_LOCK.acquire(blocking=wait):
        raise CallbackError(
            "mjcb_control is held by another simulation in this process (it is process-global): "
            "run simulations one at a time per process, or use separate processes"
        )
    try:
        if mujoco.get_mjcb_control() is not None:
            raise CallbackError(
                "an mjcb_control callback is already installed by other code: remove it first"
            )
        messages: list[str] = []
        previous = mujoco.get_mju_user_warning()
        if capture_warnings:
            mujoco.set_mju_user_warning(lambda msg: messages.append(" ".join(str(msg).split())))
        mujoco.set_mjcb_control(callback)
        try:
            yield messages
        finally:
            mujoco.set_mjcb_control(None)
            if capture_warnings:
                mujoco.set_mju_user_warning(previous)
    finally:
        _HOOK_LOCK.release()
