"""Reading scenario YAML so that no file can exhaust the machine or pass silently as something else.

- The file must be a regular file of at most MAX_SCENARIO_BYTES (not /dev/zero, a FIFO or a
  directory), UTF-8 text.
- `StrictLoader` (a SafeLoader) refuses anchors and aliases (no alias bombs: a scenario has no
  use for them), duplicate mapping keys (the last one would silently win) and nesting deeper
  than MAX_YAML_DEPTH (no RecursionError).

Every refusal is a ScenarioError naming the file (and the line for YAML errors).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import yaml

from tether_base.errors import ScenarioError

__all__ = ["MAX_SCENARIO_BYTES", "MAX_YAML_DEPTH", "StrictLoader", "load_yaml", "top_level",
           "read_scenario_text"]

MAX_SCENARIO_BYTES = 1_000_000
MAX_YAML_DEPTH = 50


class StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors/aliases or duplicate keys, and with a nesting limit."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f"alias *{event.anchor} is not allowed in a scenario (no anchors "
                "or aliases: write the values out)", event.start_mark)
        event = self.peek_event()
        if getattr(event, "anchor", None) is not None:
            raise yaml.composer.ComposerError(
                None, None, f"anchor &{event.anchor} is not allowed in a scenario (no anchors "
                "or aliases: write the values out)", event.start_mark)
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_YAML_DEPTH} levels", event.start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the base class reports it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"duplicate key {key!r} (each key may appear once)", key_node.start_mark)
        return super().construct_mapping(node, deep)


def load_yaml(text: str, where: str):
    """The YAML document of `text` by StrictLoader; errors are ScenarioError naming `where`."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:  # one line: file, line, column and the problem
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        context = getattr(exc, "context", None)
        raise ScenarioError(f"{where}: malformed YAML{at}: {problem}"
                            + (f" ({' '.join(context.split())})" if context else "")) from None
    except RecursionError:
        raise ScenarioError(f"{where}: malformed YAML: nested too deeply") from None


def top_level(raw, where: str, what: str, known) -> str:
    """Check a document's top level (a mapping of `known` fields with a `name` of
    [A-Za-z0-9_-]) for a scenario or a campaign file; returns the name."""
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: a {what} must be a YAML mapping")
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise ScenarioError(f"{where}: unknown top-level field(s) {unknown}; "
                            f"known: {sorted(known)}")
    name = raw.get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise ScenarioError(f"name = {name!r}: must be a non-empty string of [A-Za-z0-9_-]")
    return name


def read_scenario_text(path: str | Path) -> str:
    """The text of a scenario file: a regular file of at most MAX_SCENARIO_BYTES, UTF-8."""
    shown = str(path) if len(str(path)) <= 200 else str(path)[:200] + "..."
    try:
        # O_NONBLOCK: a FIFO must not block the open; it is refused below like /dev/zero
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise ScenarioError(f"cannot read scenario {shown}: not a regular file")
            data = f.read(MAX_SCENARIO_BYTES + 1)
    except ScenarioError:
        raise
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {shown}: {exc.strerror or exc}") from None
    except ValueError as exc:  # e.g. a NUL byte in the path
        raise ScenarioError(f"cannot read scenario {shown}: {exc}") from None
    if len(data) > MAX_SCENARIO_BYTES:
        raise ScenarioError(f"{shown}: the file is larger than {MAX_SCENARIO_BYTES:,} bytes "
                            "(a scenario file must be at most that)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ScenarioError(f"{shown}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line "
                            f"{line}, offset {exc.start}): save the scenario as UTF-8") from None
