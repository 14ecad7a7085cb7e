"""A test helper: a call that must return within a deadline (a hang fails the test)."""

from __future__ import annotations

import threading


def with_deadline(fn, seconds=5.0):
    """fn() in a thread; fails the test if it has not returned within ``seconds``."""
    out = {}

    def target():
        try:
            out["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            out["error"] = exc

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"still running after {seconds} s"
    if "error" in out:
        raise out["error"]
    return out.get("value")
