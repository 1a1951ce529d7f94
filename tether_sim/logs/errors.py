"""Errors and warnings raised by the MCAP log writer and reader.

Every error says what was wrong and what is allowed. All errors subclass ``ValueError``
(through :class:`LogError`), so callers that catch bad input generically keep working; the two
file-system cases also subclass the matching ``OSError`` so ``except FileNotFoundError`` works.
"""

from __future__ import annotations

from tether_msgs_py.errors import MessageDefinitionError as _ContractDefinitionError

__all__ = [
    "LogError",
    "LogFormatError",
    "LogNotFoundError",
    "LogWriteError",
    "LogExistsError",
    "MessageDefinitionError",
    "TruncatedLogWarning",
]


class LogError(ValueError):
    """Base class of every error raised by :mod:`tether_sim.logs`."""


class LogFormatError(LogError):
    """The file is not a readable ROS 2 MCAP log (not MCAP, wrong profile, damaged record)."""


class LogNotFoundError(LogError, FileNotFoundError):
    """The log file does not exist."""


class LogWriteError(LogError):
    """Bad input to the writer: unknown topic or field, wrong value type, writer closed."""


class LogExistsError(LogWriteError, FileExistsError):
    """The output file (or its ``.part`` file) already exists and ``overwrite`` is False."""


class MessageDefinitionError(LogError, _ContractDefinitionError):
    """A ``.msg`` definition cannot be found or parsed, or a type name is malformed.

    The writer re-raises the contract's error (tether_msgs_py.errors) as this one, so both
    ``except LogError`` and ``except tether_msgs_py.errors.MessageDefinitionError`` catch it.
    """


class TruncatedLogWarning(UserWarning):
    """The log has no valid summary/footer (writer killed); it was read up to the damage."""
