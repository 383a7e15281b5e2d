"""MuJoCo's process-global callback slots: ``mjcb_control`` held by one simulation at a time,
and the compiled contact filter and sensor callback shared by all that use them.

``mjcb_control`` is one slot per process, and while a Python callback sits in it every
model compile in the process fails. :func:`control_hook` installs a callback (Python
or a C function pointer) for a ``with`` block under a lock, always removes it (also
when the controller raises), and optionally routes MuJoCo's warnings into a list.
Used by the single-run loop (:mod:`.closed_loop`) and the batched engine (:mod:`.engine`).

:class:`shared_hook` holds a slot (``mjcb_contactfilter``, ``mjcb_sensor``) for a compiled
callback that leaves alone the models it was not made for, so nested and concurrent blocks
share one installation (:mod:`.ground_step`, :mod:`.contact_sensor`).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import Any

import mujoco

from ..errors import CallbackError

_HOOK_LOCK = threading.Lock()
_SHARED_LOCK = threading.Lock()
_SHARED_USERS: dict[str, int] = {}  # slot: the blocks holding it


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


class shared_hook:  # noqa: N801 - used as a function: ``with shared_hook(slot, fn) as ours``
    """MuJoCo's callback ``slot`` (e.g. ``"mjcb_sensor"``) set to ``callback()`` (a C function
    pointer, had on entry) for the block, shared by nested and concurrent blocks: the first
    installs it, the last out removes it. Entered as False, installing nothing, where other
    code holds the slot (the caller then does the work another way); a callback set by other
    code since is left in place. A class, not a generator: a loop may enter it at every sample."""

    def __init__(self, slot: str, callback: Callable[[], Any]) -> None:
        self.slot, self.callback, self.ours = slot, callback, False

    def __enter__(self) -> bool:
        with _SHARED_LOCK:  # (the callback compiled under it too: one, whichever thread comes first)
            fn = self.callback()
            held = getattr(mujoco, "get_" + self.slot)()
            if not _SHARED_USERS.get(self.slot):
                if held is not None:
                    return False
                getattr(mujoco, "set_" + self.slot)(fn)
            elif held is not fn:  # other code replaced it since the first block came in
                return False
            _SHARED_USERS[self.slot] = _SHARED_USERS.get(self.slot, 0) + 1
            self.ours = True
        return True

    def __exit__(self, *exc: object) -> None:
        if self.ours:
            with _SHARED_LOCK:
                _SHARED_USERS[self.slot] -= 1
                if not _SHARED_USERS[self.slot] and getattr(mujoco, "get_" + self.slot)() is self.callback():
                    getattr(mujoco, "set_" + self.slot)(None)
