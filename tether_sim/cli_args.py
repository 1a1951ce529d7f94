"""Argument types of the command lines: every value checked while argparse parses it.

A bad value ends the command before anything starts, with argparse's usage line and exit 2,
naming the option and what it takes ("argument --rate: 'nan' is not allowed: must be a
finite number >= 0 ..."). The environment's ROS_DOMAIN_ID is checked as early
(`check_environment`).
"""

from __future__ import annotations

import argparse
import math
import os
import re

__all__ = ["CommandParser", "positive_int", "nonnegative_float", "positive_float",
           "positive_number", "rate_factor",
           "domain_id", "output_folder", "output_file", "topic_name", "scheduler_address",
           "SCHEDULER_ADDRESS",
           "check_environment"]

_MAX_SECONDS = 1e9  # about 32 years: a larger wait or timeout is a typo, not a plan
# a Dask scheduler: scheme://host:port
SCHEDULER_ADDRESS = re.compile(r"(tcp|tls|ucx|ws|wss)://[A-Za-z0-9_.\-\[\]:]+:[0-9]{1,5}")
MIN_RATE, MAX_RATE = 1e-6, 1e9  # a real-time factor: slower is a hang, faster is "at once" (0)


class CommandParser(argparse.ArgumentParser):
    """argparse with the project's one-line errors: `tethersim: error: argument --rate: ...`
    and exit 2 (the usage is one `-h` away), like every other refusal of bad input."""

    def error(self, message: str):
        command = self.prog.split()[0]
        self.exit(2, f"{command}: error: {message} (see {self.prog} -h)\n")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0 of at most _MAX_SECONDS (a rate, a wait in seconds)."""
    value = _number(text)
    if not 0 <= value <= _MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number "
                                         f">= 0 and <= {_MAX_SECONDS:g}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 of at most _MAX_SECONDS (a timeout in seconds)."""
    value = _number(text)
    if not 0 < value <= _MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number "
                                         f"> 0 and <= {_MAX_SECONDS:g}")
    return value


def positive_number(text: str) -> float:
    """A finite number > 0 (a weight, a length, a mass: the model's bounds check the rest)."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number > 0")
    return value


def rate_factor(text: str) -> float:
    """A real-time factor: 0 (as fast as possible) or MIN_RATE..MAX_RATE."""
    value = _number(text)
    if value != 0 and not MIN_RATE <= value <= MAX_RATE:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be 0 (as fast as "
                                         f"possible) or {MIN_RATE:g} to {MAX_RATE:g}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (worker counts, case limits)."""
    try:
        value = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be >= 1")
    return value


def domain_id(text: str) -> int:
    """A ROS_DOMAIN_ID DDS accepts here (tether_sim.domains)."""
    from tether_base.errors import ParameterError
    from tether_sim.domains import check_domain_id

    try:
        return check_domain_id(text, "the domain id")
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be "
                                         f"{exc.allowed}") from None


def output_folder(text: str) -> str:
    """A folder to write into: absent (it is made) or a directory, never a file."""
    if not text:
        raise argparse.ArgumentTypeError("an empty path")
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a folder")
    return text


def output_file(text: str) -> str:
    """A file to write: not empty, not a directory, in a folder that exists."""
    if not text:
        raise argparse.ArgumentTypeError("an empty path")
    if os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a file")
    if os.path.exists(text) and not os.path.isfile(text):  # written then renamed over it
        raise argparse.ArgumentTypeError(f"{text!r} is not a regular file (a FIFO, a device)")
    parent = os.path.dirname(text) or "."
    if not os.path.isdir(parent):
        raise argparse.ArgumentTypeError(f"{text!r}: {parent!r} is not a folder that exists")
    return text


_TOPIC = re.compile(r"/?[A-Za-z_~{][A-Za-z0-9_/{}~]*")


def topic_name(text: str) -> str:
    """A ROS 2 topic name (letters, digits, _ and /; not empty)."""
    if not _TOPIC.fullmatch(text) or "//" in text or text.endswith("/"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a ROS 2 topic name")
    return text


def scheduler_address(text: str) -> str:
    """A Dask scheduler address (SCHEDULER_ADDRESS), e.g. tcp://127.0.0.1:8786."""
    if not SCHEDULER_ADDRESS.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a scheduler address "
                                         "(scheme://host:port, e.g. tcp://127.0.0.1:8786)")
    return text


DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")  # rmw's spellings


def check_environment(parser: argparse.ArgumentParser, command: str) -> None:
    """The environment variables the commands that join a ROS graph read: ROS_DOMAIN_ID,
    ROS_AUTOMATIC_DISCOVERY_RANGE (a misspelt range is not loopback) and, for run,
    TETHERSIM_DOMAIN_LOCK_DIR (a folder)."""
    if command not in ("run", "replay"):
        return
    value = os.environ.get("ROS_DOMAIN_ID")
    if value:
        try:
            domain_id(value)
        except argparse.ArgumentTypeError as exc:
            parser.error(f"environment variable ROS_DOMAIN_ID: {exc}")
    scope = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    if scope and scope not in DISCOVERY_RANGES:
        parser.error(f"environment variable ROS_AUTOMATIC_DISCOVERY_RANGE: {scope!r} is not "
                     f"allowed: must be one of {', '.join(DISCOVERY_RANGES)} (unset: LOCALHOST)")
    locks = os.environ.get("TETHERSIM_DOMAIN_LOCK_DIR")
    if command == "run" and locks and os.path.exists(locks) and not os.path.isdir(locks):
        parser.error(f"environment variable TETHERSIM_DOMAIN_LOCK_DIR: {locks!r} is a file, "
                     "not a folder")
