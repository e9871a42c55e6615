"""Keep what native libraries print (PyBullet's GUI start-up, Ray's C++ core) off the
user's terminal: they write straight to file descriptors 1 and 2, past Python."""
from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def silenced(fds: tuple[int, ...] = (1, 2)):
    """Point the given file descriptors at /dev/null for the duration."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in fds}
    with open(os.devnull, "w") as devnull:
        for fd in fds:
            os.dup2(devnull.fileno(), fd)
        try:
            yield
        finally:
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
