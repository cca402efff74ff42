"""The PyBullet world: robot model, sensors, scenes, object sets, disturbances."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def quiet_native_output() -> Iterator[None]:
    """Silence what PyBullet's C code prints to stdout/stderr (build time, EGL driver banners).

    Those lines bypass Python's streams, so the file descriptors themselves are pointed at the null
    device for the duration; Python-level errors still propagate as exceptions.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


# The first import prints the build date; every sim module imports pybullet after this one.
with quiet_native_output():
    import pybullet  # noqa: F401
