"""Bounded YAML reading of the files a user hands over: scene files and policy records (internal).

:func:`load_file` reads one YAML document with every cost bounded before it is paid:

* the file is at most :data:`MAX_FILE_BYTES` (1 MB), read with that many bytes at most;
* the document is composed here from the parser's events, without recursion, and refused as
  soon as it nests deeper than :data:`MAX_DEPTH`, holds a scalar longer than
  :data:`MAX_SCALAR_CHARS` (a number longer than :data:`MAX_NUMBER_CHARS`), or has more than
  :data:`MAX_NODES` nodes *after alias expansion*: an alias ``*a`` counts every node of the
  anchored value again, so a "billion laughs" bomb of a few hundred bytes is refused at the
  alias that crosses the bound instead of being walked later. Aliases themselves are allowed
  (a repeated normal or rotation is fine); an alias inside its own anchored value (a recursive
  structure) is refused;
* every scalar is converted where it is read, so a value YAML cannot convert (a timestamp
  ``2001-13-45``, an integer of 5000 digits, bad base64 after ``!!binary``) is reported by its
  field.

Every problem raises the caller's error class (for example
:class:`~dcm_gym.errors.ScenarioError`) with the file name and the field's YAML path, such as
``bomb.yaml: description[3][0]: YAML aliases expand to more than 50000 values ...``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from dcm_gym._validation import short
from dcm_gym.errors import DcmGymError

__all__ = [
    "load_file",
    "load_text",
    "MAX_FILE_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_SCALAR_CHARS",
    "MAX_NUMBER_CHARS",
]

#: Largest file read, bytes (1 MB); the shipped scenes are 1-3 KB.
MAX_FILE_BYTES = 1_000_000
#: Deepest nesting of lists and mappings (a scene needs 5: contacts.c1.rotation[0][0]).
MAX_DEPTH = 32
#: Most nodes of a document, every alias counted as the nodes of the value it repeats
#: (a scene of 256 contacts with rotation matrices has about 10000).
MAX_NODES = 50_000
#: Longest scalar (a string, a number, a base64 block), characters.
MAX_SCALAR_CHARS = 10_000
#: Longest scalar that YAML reads as a number, characters.
MAX_NUMBER_CHARS = 100

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_NUMBER_TAGS = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")
_STR_TAG = "tag:yaml.org,2002:str"
_CONVERSION_ERRORS = (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError)


class _Frame:
    """A list or mapping being composed: its node, where it sits and its expanded size."""

    __slots__ = ("node", "parent", "label", "size", "key", "is_sequence")

    def __init__(self, node: yaml.Node, parent: _Frame | None, label: str | None):
        self.node = node
        self.parent = parent  # the frame holding this one (None for the document's root)
        self.label = label  # this node's path step in the parent: "[3]" or ".name"
        self.size = 1
        self.key: yaml.Node | None = None  # a mapping's key waiting for its value
        self.is_sequence = isinstance(node, yaml.SequenceNode)

    def child_label(self) -> str:
        """Path step of the next node composed into this one."""
        if self.is_sequence:
            return f"[{len(self.node.value)}]"
        if self.key is None:
            return ".<key>"
        key = self.key.value if isinstance(self.key, yaml.ScalarNode) else "<key>"
        return "." + (key if len(key) <= 40 else short(key, 40))


def _clip(text: str, limit: int) -> str:
    """A YAML error's text on one line, cut to ``limit`` characters (quoted in a message)."""
    text = " ".join(text.replace('in "<unicode string>", ', "at ").split())
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


def _path(frame: _Frame | None, last: str = "") -> str:
    """The YAML path of a frame's next child (built only for an error message)."""
    steps = [last]
    while frame is not None and frame.label is not None:
        steps.append(frame.label)
        frame = frame.parent
    return "".join(reversed(steps)).removeprefix(".") or "<top level>"


def load_file(path: str | Path, error: type[DcmGymError], *, what: str = "file") -> Any:
    """Read one YAML document from a file with every cost bounded (see the module docstring).

    Args:
        path: the file.
        error: exception class raised for every problem (a :class:`DcmGymError` subclass).
        what: what the file is, for the not-found message ("scenario file", ...).

    Returns:
        The document as plain Python values (None for an empty file).

    Raises:
        error: the file is missing, not a regular file, larger than :data:`MAX_FILE_BYTES`,
            not UTF-8, not YAML, or breaks one of the bounds; the message names the file and,
            where there is one, the field.
    """
    path = Path(path)
    if not path.is_file():
        raise error(f"{what} not found: {_clip(str(path), 300)}")
    try:
        with path.open("rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise error(f"{path.name}: cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(
            f"{path.name}: larger than the limit of {MAX_FILE_BYTES} bytes (1 MB) for a {what}"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{path.name}: not UTF-8 text (byte {exc.start} is {data[exc.start]:#04x})"
        ) from None
    return load_text(text, error, where=path.name)


def load_text(text: str, error: type[DcmGymError], *, where: str = "<text>") -> Any:
    """Parse one YAML document from a string with the bounds of :func:`load_file`.

    Args:
        text: the YAML text (at most :data:`MAX_FILE_BYTES` characters).
        error: exception class raised for every problem.
        where: label at the start of every message (usually the file name).

    Returns:
        The document as plain Python values (None for an empty document).
    """
    if len(text) > MAX_FILE_BYTES:
        raise error(f"{where}: longer than the limit of {MAX_FILE_BYTES} characters")
    loader = _LOADER(text)
    try:
        try:
            loader.get_event()  # stream start
            if loader.check_event(yaml.StreamEndEvent):
                return None
            loader.get_event()  # document start
            root = _compose(loader, error, where)
            loader.get_event()  # document end
            if not loader.check_event(yaml.StreamEndEvent):
                raise error(f"{where}: expected a single YAML document, found a second one")
        except yaml.YAMLError as exc:
            raise error(f"{where}: not valid YAML ({_clip(str(exc), 300)})") from None
        try:
            return loader.construct_document(root)
        except _CONVERSION_ERRORS as exc:
            raise error(f"{where}: not valid YAML ({_clip(str(exc), 300)})") from None
    finally:
        loader.dispose()


def _compose(loader, error: type[DcmGymError], where: str) -> yaml.Node:
    """Compose the document's node graph from the events, checking every bound on the way."""
    top: _Frame | None = None  # the innermost open list or mapping
    depth = 0
    anchors: dict[str, yaml.Node] = {}
    anchored: set[int] = set()  # ids of the anchored lists and mappings
    sizes: dict[int, int] = {}  # id(node) -> expanded node count of a finished anchored node
    expanded = 0  # nodes so far, every alias counted as the nodes it repeats
    aliased = False

    def fail(message: str) -> DcmGymError:
        label = top.child_label() if top is not None else ""
        return error(f"{where}: {_path(top, label)}: {message}")

    while True:
        event = loader.get_event()
        kind = type(event)
        if kind is yaml.ScalarEvent:
            node = _scalar(loader, event, fail)
            size = 1
            expanded += 1
            if event.anchor is not None:
                anchors[event.anchor] = node
                sizes[id(node)] = 1
        elif kind is yaml.AliasEvent:
            node = anchors.get(event.anchor)
            if node is None:
                raise fail(f"alias *{event.anchor[:40]} names no anchor before it")
            size = sizes.get(id(node))
            if size is None:
                raise fail(f"alias *{event.anchor[:40]} is inside its own anchor")
            expanded += size
            aliased = True
        elif kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
            if depth >= MAX_DEPTH:
                raise fail(f"nested deeper than {MAX_DEPTH} levels")
            node_class = yaml.SequenceNode if kind is yaml.SequenceStartEvent else yaml.MappingNode
            tag = event.tag
            if tag is None or tag == "!":
                tag = loader.resolve(node_class, None, event.implicit)
            node = node_class(tag, [], event.start_mark, None, flow_style=event.flow_style)
            if event.anchor is not None:
                anchors[event.anchor] = node  # before its items, so a recursive alias is seen
                anchored.add(id(node))
            expanded += 1
            top = _Frame(node, top, None if top is None else top.child_label())
            depth += 1
        elif kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
            node, size = top.node, top.size  # its nodes are in ``expanded`` already
            node.end_mark = event.end_mark
            if id(node) in anchored:
                sizes[id(node)] = size
            top = top.parent
            depth -= 1
        else:  # pragma: no cover - the parser emits no other event inside a document
            raise fail(f"unexpected YAML event {kind.__name__}")
        if expanded > MAX_NODES:
            raise fail(
                f"YAML aliases expand to more than {MAX_NODES} values (an alias counts every "
                "value it repeats); write the values out or use fewer aliases"
                if aliased
                else f"more than {MAX_NODES} YAML values (a scene has a few hundred)"
            )
        if kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
            continue
        if top is None:
            return node
        top.size += size
        if top.is_sequence:
            top.node.value.append(node)
        elif top.key is None:
            top.key = node
        else:
            top.node.value.append((top.key, node))
            top.key = None


def _scalar(loader, event: yaml.ScalarEvent, fail) -> yaml.ScalarNode:
    """A scalar node, bounded in length and converted at once so errors name its field."""
    value = event.value
    if len(value) > MAX_SCALAR_CHARS:
        raise fail(f"a value of {len(value)} characters (at most {MAX_SCALAR_CHARS})")
    tag = event.tag
    if tag is None or tag == "!":
        tag = loader.resolve(yaml.ScalarNode, value, event.implicit)
    if tag in _NUMBER_TAGS and len(value) > MAX_NUMBER_CHARS:
        raise fail(f"a number of {len(value)} characters (at most {MAX_NUMBER_CHARS})")
    node = yaml.ScalarNode(tag, value, event.start_mark, event.end_mark, style=event.style)
    if tag != _STR_TAG:
        try:
            loader.construct_object(node)  # cached: construct_document reuses the value
        except _CONVERSION_ERRORS as exc:
            raise fail(f"cannot be read ({_clip(str(exc), 200)})") from None
    return node
