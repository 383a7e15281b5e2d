"""Output folders: one writer at a time (``paths.locked``)."""

import os
import signal
import socket
import subprocess
import sys
import textwrap

import pytest

from spherebot_mj.errors import UsageError
from spherebot_mj.paths import LOCK_FILE, locked

HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from spherebot_mj.paths import locked
    with locked(Path(sys.argv[1]), what="validate"):
        print("held", flush=True)
        time.sleep(120)
""")


def _holder(folder):
    """A process that holds ``folder`` until killed (it says "held" once it does)."""
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p


def test_a_held_folder_is_refused_in_one_line_naming_its_writer(tmp_path):
    p = _holder(tmp_path)
    try:
        with pytest.raises(UsageError) as err:
            with locked(tmp_path, what="sweep", label=f"out = {tmp_path} (--out)"):
                pytest.fail("entered a folder another process holds")
        text = str(err.value)
        assert text.startswith(f"out = {tmp_path} (--out): validate (pid {p.pid} on {socket.gethostname()}, "
                               "started ")
        assert "is writing there now" in text and "\n" not in text
    finally:
        p.kill()
        p.wait()


def test_the_lock_of_a_killed_writer_does_not_block(tmp_path):
    p = _holder(tmp_path)
    os.kill(p.pid, signal.SIGKILL)  # no clean-up: its text stays in the lock file
    p.wait()
    assert f"pid {p.pid}" in (tmp_path / LOCK_FILE).read_text()
    with locked(tmp_path, what="validate"):
        assert f"pid {os.getpid()}" in (tmp_path / LOCK_FILE).read_text()
        with pytest.raises(UsageError, match=f"pid {os.getpid()}"):  # held: by this process now
            with locked(tmp_path, what="validate"):
                pass
    with locked(tmp_path, what="validate"):  # released at the end of the block
        pass
