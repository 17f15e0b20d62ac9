"""YAML composed to plain data with the 1-based line of every value and key.

PyYAML's ``safe_load`` drops where things were written; input errors here must say
``plan.yaml:42``. :func:`compose` parses text to a node tree (each node keeps its ``start_mark``)
and :func:`build` turns that tree into plain data plus two line tables keyed by path tuples
(``("checks", 3, "limit_pct")``): where each value starts and where each mapping key is written.
Duplicate keys, which PyYAML would silently overwrite, are errors.

The plan reader (:mod:`edtest.plan.yamlfile`) and the bench-profile reader
(:mod:`edtest.bench.profile_yaml`) both build on this; they differ only in the parameters of
:func:`build` (error class, merge keys, plain keys, wording) and in how they report parse errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import yaml

from edtest.errors import InputError

PathKey = tuple[Any, ...]


class MarkedLoader(yaml.SafeLoader):
    """SafeLoader that exposes composed nodes (with their ``start_mark``) for :func:`build`."""


@dataclass
class MarkedTree:
    """Plain data with the 1-based line of every value and of every mapping key, by path."""

    data: Any
    value_lines: dict[PathKey, int] = field(default_factory=dict)
    key_lines: dict[PathKey, int] = field(default_factory=dict)


#: Most characters of one YAML file (plan, vehicle file, bench profile), and most values it may
#: expand to (an alias repeats its anchor: "billion laughs" stops here, not in a MemoryError).
MAX_YAML_CHARS = 1_000_000
MAX_YAML_VALUES = 200_000


def compose(text: str) -> yaml.Node | None:
    """Parse YAML text to its node tree (None for an empty document).

    Raises
    ------
    yaml.YAMLError
        The text is not valid YAML (callers turn it into their own error with the line).
    """
    if len(text) > MAX_YAML_CHARS:
        raise yaml.YAMLError(f"the file has {len(text):,} characters; the limit is "
                             f"{MAX_YAML_CHARS:,}".replace(",", " "))
    return yaml.compose(text, Loader=MarkedLoader)


def dotted(path: PathKey) -> str:
    """``("checks", 3, "limit_pct")`` -> ``"checks[3].limit_pct"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def build(
    node: yaml.Node,
    *,
    file: str,
    error: type[InputError],
    merge_keys: bool,
    plain_keys: bool,
    duplicate_message: Callable[[Any, int], str],
    field_name: Callable[[PathKey], str] = dotted,
) -> MarkedTree:
    """Turn a composed node into plain data, recording each node's line under its path.

    Parameters
    ----------
    node
        The root node from :func:`compose`.
    file
        The file name put into errors.
    error
        The :class:`~edtest.errors.InputError` subclass to raise.
    merge_keys
        Resolve YAML merge keys (``<<: *anchor``); if False a ``<<`` key is left to PyYAML's
        constructor (which refuses it).
    plain_keys
        Reject keys that are not a str, int, float or bool (``a key must be a plain name``).
    duplicate_message
        The message for a duplicate key, from the key and the line it was first written on.
    field_name
        How a path is written as the error's field (default :func:`dotted`).

    Raises
    ------
    InputError
        (Of class ``error``) a duplicate key, or a non-plain key when ``plain_keys``.
    yaml.YAMLError
        A node PyYAML cannot construct (unknown tag, ...).
    """
    constructor = MarkedLoader("")
    tree = MarkedTree(None)

    count = [0]

    def walk(n: yaml.Node, path: PathKey) -> Any:
        count[0] += 1
        if count[0] > MAX_YAML_VALUES:
            raise error(f"the YAML expands to more than {MAX_YAML_VALUES:,} values (aliases of "
                        "anchors repeat their values); that is the limit".replace(",", " "),
                        file=file, line=n.start_mark.line + 1)
        tree.value_lines[path] = n.start_mark.line + 1
        if isinstance(n, yaml.MappingNode):
            if merge_keys:
                constructor.flatten_mapping(n)  # resolves YAML merge keys (<<)
            out: dict[Any, Any] = {}
            for key_node, value_node in n.value:
                key = constructor.construct_object(key_node, deep=True)
                key_line = key_node.start_mark.line + 1
                if plain_keys and not isinstance(key, (str, int, float, bool)):
                    raise error(f"a key must be a plain name, got {key!r}", file=file,
                                line=key_line)
                if key in out:
                    first = tree.key_lines[path + (key,)]
                    raise error(duplicate_message(key, first), file=file, line=key_line,
                                field=field_name(path + (key,)))
                tree.key_lines[path + (key,)] = key_line
                out[key] = walk(value_node, path + (key,))
            return out
        if isinstance(n, yaml.SequenceNode):
            return [walk(item, path + (i,)) for i, item in enumerate(n.value)]
        return constructor.construct_object(n, deep=True)

    tree.data = walk(node, ())
    return tree
