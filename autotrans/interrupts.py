"""Ctrl-C, noted as well as raised, so that no import or native library can swallow it.

Python turns SIGINT into a KeyboardInterrupt wherever the interpreter happens to be, and some
places drop it: an exception in a weakref callback during an import is only printed ("Exception
ignored in ..."), and numpy's C import inside PyBullet's turns it into an ImportError or loses it.
:data:`INTERRUPTS` keeps a note of every Ctrl-C; the command line re-raises a swallowed one at
its next safe point (:meth:`Interrupts.check`) and ends with exit status 130 in any case.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class Interrupts:
    """The SIGINT handler of the command line: note the interrupt, then raise KeyboardInterrupt."""

    def __init__(self) -> None:
        self.seen = False

    def handler(self, signum: int, frame: Any) -> None:
        """The signal handler."""
        self.seen = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if Ctrl-C was pressed and something swallowed it."""
        if self.seen:
            raise KeyboardInterrupt

    @contextmanager
    def installed(self) -> Iterator[None]:
        """Install the handler for the duration; nested uses keep the outer one.

        Only in the main thread, and only over Python's default handler: a parent that ignores
        SIGINT (``nohup``, ``cmd &`` in a script) or a host with its own handler keeps its choice.
        """
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        previous = signal.getsignal(signal.SIGINT)
        if previous == self.handler:  # nested: the outer use already notes interrupts
            yield
            return
        self.seen = False
        if previous is not signal.default_int_handler:
            yield
            return
        signal.signal(signal.SIGINT, self.handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


INTERRUPTS = Interrupts()
