"""Find ``.msg`` definitions and build rosbag2-style ``ros2msg`` schemas, without ROS.

A log embeds, for each topic type, the type's ``.msg`` text followed by the text of every
non-primitive type it uses (recursively, each once), each preceded by a line of 80 ``=`` and a
line ``MSG: pkg/Name``. This is what rosbag2's ``LocalMessageDefinitionSource`` writes (the
``ros2msg`` encoding of rosbag2's ``docs/message_definition_encoding.md``): the file text is kept
verbatim, comments included (so units in field comments travel with the log), dependencies are
appended depth first in sorted order, and both ``mcap-ros2-support`` and ``rosbags`` parse it.

Where definitions are looked up, first hit wins:

1. ``extra_dirs`` given by the caller, each laid out as ``<dir>/<pkg>/msg/<Name>.msg``;
2. this repository (``<repo>/tether_msgs/msg/TetherState.msg``; repo = the parent of
   ``tether_msgs_py/``), so the project's own messages need no build;
3. ``<sys.prefix>/share/<pkg>/msg/<Name>.msg`` (where the ROS wheels install std_msgs etc.);
4. the ament index (``ament_index_python``, from ``AMENT_PREFIX_PATH``) when available;
5. a built-in table of the standard types the project uses (Header, Time, Duration, Clock).
"""

from __future__ import annotations

import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

from tether_msgs_py.errors import MessageDefinitionError

__all__ = [
    "SEPARATOR",
    "PRIMITIVE_TYPES",
    "FieldSpec",
    "normalize_type_name",
    "short_type_name",
    "find_msg_file",
    "load_msg_text",
    "parse_fields",
    "build_ros2msg_schema",
    "parse_ros2msg_schema",
]

SEPARATOR = "=" * 80

PRIMITIVE_TYPES = frozenset(
    {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string", "wstring",
    }
)

# Field lists of the ROS 2 standard definitions (comments dropped), used only when no
# installed .msg file is found.
_BUILTIN_DEFINITIONS = {
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec\n",
    "rosgraph_msgs/msg/Clock": "builtin_interfaces/Time clock\n",
}

_TYPE_NAME = re.compile(r"^([a-z][a-z0-9_]*)/(?:msg/)?([A-Z][A-Za-z0-9]*)$")
_REPO_ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class FieldSpec:
    """One field of a message: ``type_name`` is a primitive or a normalized 'pkg/msg/Name'."""

    name: str
    type_name: str
    is_array: bool
    array_length: int | None = None  # T[N]: fixed size, no count on the wire; None: T[], T[<=N]

    @property
    def is_primitive(self) -> bool:
        return self.type_name in PRIMITIVE_TYPES


def normalize_type_name(type_name: str) -> str:
    """Return 'pkg/msg/Name' for 'pkg/msg/Name' or 'pkg/Name'.

    Raises:
        MessageDefinitionError: the name is not of either form.
    """
    match = _TYPE_NAME.match(type_name.strip()) if isinstance(type_name, str) else None
    if match is None:
        raise MessageDefinitionError(
            f"message type name {type_name!r} is not of the form 'pkg/msg/Name' or 'pkg/Name'"
        )
    return f"{match.group(1)}/msg/{match.group(2)}"


def short_type_name(type_name: str) -> str:
    """Return 'pkg/Name' (the form used in .msg fields and in ``MSG:`` lines)."""
    pkg, _, name = normalize_type_name(type_name).split("/")
    return f"{pkg}/{name}"


def _candidate_files(type_name: str, extra_dirs: Iterable[os.PathLike | str]) -> Iterator[Path]:
    pkg, _, name = type_name.split("/")
    rel = Path(pkg) / "msg" / f"{name}.msg"
    for base in (*map(Path, extra_dirs), _REPO_ROOT, Path(sys.prefix) / "share"):
        yield base / rel
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return
    try:
        yield Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"
    except (LookupError, OSError, ValueError):
        return


def find_msg_file(type_name: str, extra_dirs: Iterable[os.PathLike | str] = ()) -> Path | None:
    """Return the first ``.msg`` file found for ``type_name`` (search order in module doc)."""
    full = normalize_type_name(type_name)
    for candidate in _candidate_files(full, extra_dirs):
        if candidate.is_file():
            return candidate
    return None


def load_msg_text(type_name: str, extra_dirs: Iterable[os.PathLike | str] = ()) -> str:
    """Return the ``.msg`` text of ``type_name`` (file text verbatim, or the built-in table).

    Raises:
        MessageDefinitionError: no definition found; the message lists where it looked.
    """
    full = normalize_type_name(type_name)
    extra_dirs = tuple(extra_dirs)
    path = find_msg_file(full, extra_dirs)
    if path is not None:
        return path.read_text(encoding="utf-8")
    if full in _BUILTIN_DEFINITIONS:
        return _BUILTIN_DEFINITIONS[full]
    searched = ", ".join(str(p) for p in _candidate_files(full, extra_dirs))
    raise MessageDefinitionError(
        f"no .msg definition for {full!r}; searched {searched} and the built-in table "
        f"({', '.join(sorted(_BUILTIN_DEFINITIONS))})"
    )


def _strip_comment(line: str) -> str:
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def parse_fields(text: str, package: str) -> list[FieldSpec]:
    """Parse the fields (not constants) of one ``.msg`` text; ``package`` resolves bare names.

    Raises:
        MessageDefinitionError: a line is not 'type name [default]' or 'type NAME=value'.
    """
    fields = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) < 2:
            raise MessageDefinitionError(
                f"line {lineno} of a {package} definition is not 'type name': {raw!r}"
            )
        type_token, name = parts[0], parts[1]
        if "=" in name or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # constant
        base = type_token.split("[", 1)[0].split("<=", 1)[0]
        if base in PRIMITIVE_TYPES:
            type_name = base
        elif "/" in base:
            type_name = normalize_type_name(base)
        else:
            type_name = normalize_type_name(f"{package}/{base}")
        length = None
        if "[" in type_token:
            inside = type_token.split("[", 1)[1].rstrip("]")
            if inside.isdigit():
                length = int(inside)
        fields.append(FieldSpec(name, type_name, "[" in type_token, length))
    return fields


def build_ros2msg_schema(type_name: str, extra_dirs: Iterable[os.PathLike | str] = ()) -> str:
    """Return the ``ros2msg`` schema text of ``type_name`` with its dependencies appended.

    Raises:
        MessageDefinitionError: the type or one of its dependencies has no definition.
    """
    root = normalize_type_name(type_name)
    extra_dirs = tuple(extra_dirs)
    seen = {root}

    def expand(full: str, text: str) -> str:
        parts = [text]
        package = full.split("/")[0]
        deps = sorted({f.type_name for f in parse_fields(text, package) if not f.is_primitive})
        for dep in deps:
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f"\n{SEPARATOR}\nMSG: {short_type_name(dep)}\n")
            parts.append(expand(dep, load_msg_text(dep, extra_dirs)))
        return "".join(parts)

    return expand(root, load_msg_text(root, extra_dirs))


def parse_ros2msg_schema(schema_text: str, type_name: str) -> dict[str, list[FieldSpec]]:
    """Split a ``ros2msg`` schema into {normalized type name: fields}.

    Raises:
        MessageDefinitionError: a dependency block lacks its ``MSG: pkg/Name`` line.
    """
    blocks = re.split(r"^={3,}[ \t]*$", schema_text, flags=re.MULTILINE)
    root = normalize_type_name(type_name)
    out = {root: parse_fields(blocks[0], root.split("/")[0])}
    for block in blocks[1:]:
        header, _, body = block.strip("\n").partition("\n")
        if not header.startswith("MSG:"):
            raise MessageDefinitionError(
                f"schema of {root!r}: dependency block starts with {header!r}, "
                "expected 'MSG: pkg/Name'"
            )
        full = normalize_type_name(header[4:].strip())
        out[full] = parse_fields(body, full.split("/")[0])
    return out
