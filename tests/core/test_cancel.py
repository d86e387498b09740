import threading

import pytest

from resetlab.core import cancel


def test_check_raises_only_inside_a_set_scope():
    cancel.check()  # no scope: never raises
    event = threading.Event()
    with cancel.scope(event):
        cancel.check()
        event.set()
        with pytest.raises(cancel.Cancelled):
            cancel.check()
    cancel.check()  # the scope is gone with its block


def test_scopes_are_per_thread():
    event = threading.Event()
    event.set()
    seen: list[bool] = []

    def other() -> None:
        try:
            cancel.check()
            seen.append(False)
        except cancel.Cancelled:
            seen.append(True)

    with cancel.scope(event):
        t = threading.Thread(target=other)
        t.start()
        t.join()
    assert seen == [False]
