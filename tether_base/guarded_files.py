"""One guarded way to open the files a user names: scenarios, campaigns and logs.

A path given on the command line may be a FIFO (an open blocks until a writer comes), a
character device (/dev/zero reads for ever), a directory, or a file far larger than any input
of its kind. Every reader of user files opens them here: without blocking, refusing what is
not a regular file, and refusing a size above the kind's limit, before a byte is read. The
refusal is the caller's error type (ScenarioError for scenarios and campaigns, the logs'
LogFormatError), naming the file and the limit.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

from tether_base.errors import ScenarioError

__all__ = ["open_guarded", "read_guarded_text", "check_guarded", "shown_path"]


def shown_path(path: str | Path, limit: int = 200) -> str:
    """A path for an error message: at most `limit` characters (a fuzzed path can be huge)."""
    text = str(path)
    return text if len(text) <= limit else text[:limit] + "..."


def open_guarded(path: str | Path, what: str, *, max_bytes: int | None = None,
                 error: type[Exception] = ScenarioError) -> BinaryIO:
    """`path` opened for reading in binary, if it is a regular file of at most `max_bytes`."""
    shown = shown_path(path)
    try:
        # O_NONBLOCK: a FIFO must not block the open; it is then refused as not regular
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise error(f"cannot read {what} {shown}: {exc.strerror or exc}") from None
    except (ValueError, TypeError) as exc:  # a NUL byte in the path, a path that is not text
        raise error(f"cannot read {what} {shown}: {exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "Is a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise error(f"cannot read {what} {shown}: {kind}")
        if max_bytes is not None and info.st_size > max_bytes:
            raise error(f"{shown}: the file is larger than {max_bytes:,} bytes (a {what} file "
                        "must be at most that)")
        f = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    return f


def check_guarded(path: str | Path, what: str, *, max_bytes: int | None = None,
                  error: type[Exception] = ScenarioError) -> None:
    """Raise `error` unless `path` is a regular file of at most `max_bytes` (nothing read)."""
    open_guarded(path, what, max_bytes=max_bytes, error=error).close()


def read_guarded_text(path: str | Path, what: str, max_bytes: int,
                      error: type[Exception] = ScenarioError) -> str:
    """The UTF-8 text of a regular file of at most `max_bytes`."""
    shown = shown_path(path)
    with open_guarded(path, what, max_bytes=max_bytes, error=error) as f:
        try:
            data = f.read(max_bytes + 1)  # the file may have grown since fstat
        except OSError as exc:
            raise error(f"cannot read {what} {shown}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise error(f"{shown}: the file is larger than {max_bytes:,} bytes (a {what} file must "
                    "be at most that)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise error(f"{shown}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line}, "
                    f"offset {exc.start}): save the {what} as UTF-8") from None
