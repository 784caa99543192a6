"""Silencing what C code writes to the process's file descriptors (PyBullet's banners)."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def quiet_c_output(fds: tuple[int, ...] = (1,)):
    """Send what C code writes to the file descriptors ``fds`` (default: stdout) to
    /dev/null for the duration of the block.  PyBullet's C module prints its build time to
    stderr on import and ``argv[0]=`` to stdout on every connection; from a pipe that
    output is buffered and lands in the middle of whatever the program prints later.
    C's stdio buffer is flushed inside the block, so nothing written there escapes it.
    Python's own output is flushed first and is unaffected.  A no-op where the descriptors
    cannot be duplicated."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        libc = __import__("ctypes").CDLL(None)
        flush = libc.fflush
    except (OSError, AttributeError, TypeError):  # no C library to flush (Windows)
        flush = None
    try:
        saved = [os.dup(fd) for fd in fds]
    except OSError:  # a closed descriptor: nothing to silence
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        if flush is not None:
            flush(None)
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        if flush is not None:
            flush(None)
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
