"""For the tests that start processes and check that they exit (reads /proc)."""

import time
from pathlib import Path


def running(pid: int) -> bool:
    """Alive and not a zombie (an exited process its new parent has not reaped yet)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def all_exit(pids: list[int], within_s: float) -> bool:
    """Whether every one of ``pids`` has exited within ``within_s`` (polled every 0.1 s)."""
    for _ in range(round(within_s / 0.1)):
        if not any(running(p) for p in pids):
            return True
        time.sleep(0.1)
    return not any(running(p) for p in pids)
