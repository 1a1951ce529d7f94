"""Reading scenario YAML so that no file can exhaust the machine or pass silently as something else.

- The file must be a regular file of at most MAX_SCENARIO_BYTES (not /dev/zero, a FIFO or a
  directory), UTF-8 text.
- `StrictLoader` (a SafeLoader) refuses anchors and aliases (no alias bombs: a scenario has no
  use for them), duplicate mapping keys (the last one would silently win) and nesting deeper
  than MAX_YAML_DEPTH (no RecursionError).
- Numbers follow YAML 1.2 (the core schema), not PyYAML's 1.1: `1e-12` is a float (1.1 reads
  it as text because it has no dot), `017` is seventeen (not octal fifteen), `0o17` octal,
  `0x1f` hex; `1_000`, `1:20` (sexagesimal) and `0b101` are text, which a number field refuses
  by name. Booleans and null keep PyYAML's rules.

Every refusal is a ScenarioError naming the file (and the line for YAML errors).
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from tether_base.errors import ScenarioError
from tether_base.guarded_files import read_guarded_text

__all__ = ["MAX_SCENARIO_BYTES", "MAX_YAML_DEPTH", "StrictLoader", "load_yaml", "dump_yaml",
           "top_level",
           "read_scenario_text"]

MAX_SCENARIO_BYTES = 1_000_000
MAX_YAML_DEPTH = 50


_INT_TAG, _FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_INT_12 = re.compile(r"(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)\Z")
_FLOAT_12 = re.compile(r"(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))\Z")


def _yaml12_number_resolvers() -> dict:
    """SafeLoader's implicit resolvers with its 1.1 int and float rules replaced by 1.2's
    (int first: a plain integer also matches the float pattern)."""
    table = {first: [(tag, rx) for tag, rx in entries if tag not in (_INT_TAG, _FLOAT_TAG)]
             for first, entries in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    for tag, rx, firsts in ((_INT_TAG, _INT_12, "-+0123456789"),
                            (_FLOAT_TAG, _FLOAT_12, "-+.0123456789")):
        for first in firsts:
            table.setdefault(first, []).append((tag, rx))
    return {first: entries for first, entries in table.items() if entries}


def _construct_int_12(loader, node) -> int:
    text = loader.construct_scalar(node)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)  # a leading zero is decimal in 1.2


def _construct_float_12(loader, node) -> float:
    text = loader.construct_scalar(node).lower()
    if text.lstrip("+-") == ".inf":
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    return float(text)


class StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors/aliases or duplicate keys, with a nesting limit and YAML 1.2
    numbers."""

    yaml_implicit_resolvers = _yaml12_number_resolvers()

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


StrictLoader.add_constructor(_INT_TAG, _construct_int_12)
StrictLoader.add_constructor(_FLOAT_TAG, _construct_float_12)


class _QuotingDumper(yaml.SafeDumper):
    """SafeDumper that quotes a string YAML 1.1 or 1.2 would read as another type (e.g. the
    text '1e5', which PyYAML alone writes bare), so StrictLoader reads back what was written."""


_QuotingDumper.yaml_implicit_resolvers = {
    first: list(yaml.SafeDumper.yaml_implicit_resolvers.get(first, [])) + entries
    for first, entries in _yaml12_number_resolvers().items()}
for _first, _entries in yaml.SafeDumper.yaml_implicit_resolvers.items():
    _QuotingDumper.yaml_implicit_resolvers.setdefault(_first, list(_entries))


def dump_yaml(data) -> str:
    """`data` as YAML text that load_yaml reads back unchanged (keys in their order)."""
    return yaml.dump(data, Dumper=_QuotingDumper, sort_keys=False)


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


# A name is a file name: <name>.mcap (.part while written) in a run folder
# <name>-<UTC time>[-n].partial; 100 characters leave those within NAME_MAX (255 bytes).
MAX_NAME_CHARS = 100


def top_level(raw, where: str, what: str, known) -> str:
    """Check a document's top level (a mapping of `known` fields with a `name` of
    [A-Za-z0-9_-], at most MAX_NAME_CHARS long) for a scenario or a campaign file; returns the
    name."""
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: a {what} must be a YAML mapping")
    for key in raw:
        if not isinstance(key, str):  # 5, true, null unquoted: sorted() below cannot mix them
            raise ScenarioError(f"{where}: top-level key {key!r} is not a field name: a key is "
                                f"text; known: {sorted(known)}")
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise ScenarioError(f"{where}: unknown top-level field(s) {unknown}; "
                            f"known: {sorted(known)}")
    name = raw.get("name")
    if isinstance(name, str) and len(name) > MAX_NAME_CHARS:
        raise ScenarioError(f"name = {name[:40]!r}... ({len(name):,} characters): must be at "
                            f"most {MAX_NAME_CHARS} characters (it names the run's files)")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise ScenarioError(f"name = {name!r}: must be a non-empty string of [A-Za-z0-9_-]")
    return name


def read_scenario_text(path: str | Path) -> str:
    """The text of a scenario file: a regular file of at most MAX_SCENARIO_BYTES, UTF-8."""
    return read_guarded_text(path, "scenario", MAX_SCENARIO_BYTES)
