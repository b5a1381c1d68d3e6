"""Safe YAML composition that keeps a source mark on every node.

PyYAML's node API (``compose``) is used instead of ``safe_load`` so that the
loader knows the line and column of every key and value.  Tags, anchors and
aliases are rejected while composing: a tree file is plain data, and an alias
can build a cyclic or exponentially large document.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import yaml

from frida_bt.errors import Problem, SourceMark
from frida_bt.trees.spec import Ref


class YamlRejected(Exception):
    """The text is not a plain YAML document; carries the one problem found."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(str(problem))
        self.problem = problem


def mark_of(file: str, mark: Any) -> SourceMark:
    """Return the 1-based SourceMark of a PyYAML (0-based) mark."""
    if mark is None:
        return SourceMark(file)
    return SourceMark(file, mark.line + 1, mark.column + 1)


class _Refusing:
    """Composer hook refusing tags, anchors and aliases (mixed into a loader before its Composer)."""

    file = "<string>"
    peek_event: Callable[[], Any]  # the loader's, which this is mixed into

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102 - PyYAML hook
        event = self.peek_event()
        where = mark_of(self.file, event.start_mark)
        if isinstance(event, yaml.AliasEvent):
            raise YamlRejected(Problem(where, f"YAML aliases are not allowed ('*{event.anchor}')",
                                       "write the value out; trees are plain data"))
        if getattr(event, "anchor", None) is not None:
            raise YamlRejected(Problem(where, f"YAML anchors are not allowed ('&{event.anchor}')",
                                       "write the value out; trees are plain data"))
        tag = getattr(event, "tag", None)
        if tag not in (None, "!"):
            raise YamlRejected(Problem(where, f"YAML tags are not allowed ('{tag}')",
                                       "trees are plain data: remove the tag"))
        return super().compose_node(parent, index)  # type: ignore[misc]  # the Composer after this mixin in the loader's MRO


class _PlainLoader(_Refusing, yaml.SafeLoader):
    """The pure-Python SafeLoader with the refusing composer."""


try:
    from yaml._yaml import CParser
except ImportError:  # PyYAML built without libyaml: the pure-Python parser is used
    CParser = None

if CParser is not None:

    class _FastLoader(_Refusing, yaml.composer.Composer, CParser, yaml.resolver.Resolver):
        """libyaml's parser (about 3x faster) under PyYAML's Python composer, which keeps the marks."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    _Loader: type = _FastLoader
else:
    _Loader = _PlainLoader


def compose(text: str, file: str) -> yaml.Node | None:
    """Compose ``text`` into one YAML node tree; YamlRejected on any syntax or safety problem."""
    loader = None
    try:
        # The reader checks the whole text for unprintable characters as it is built.
        loader = _Loader(text)
        loader.file = file
        return loader.get_single_node()
    except YamlRejected:
        raise
    except yaml.MarkedYAMLError as e:
        where = mark_of(file, e.problem_mark or e.context_mark)
        message = " ".join(p for p in (e.context, e.problem) if p) or "invalid YAML"
        raise YamlRejected(Problem(where, f"YAML syntax error: {message}")) from None
    except yaml.reader.ReaderError as e:
        raise YamlRejected(Problem(SourceMark(file), f"YAML error: {e.reason} (character #x{e.character:04x}, "
                                                     f"offset {e.position})")) from None
    except yaml.YAMLError as e:
        raise YamlRejected(Problem(SourceMark(file), f"YAML error: {e}")) from None
    except RecursionError:
        raise YamlRejected(Problem(SourceMark(file), "YAML nesting is too deep")) from None
    finally:
        if loader is not None:
            loader.dispose()


_CONSTRUCTOR = yaml.constructor.SafeConstructor()


def scalar(node: yaml.ScalarNode, file: str) -> Any:
    """Return a scalar node's value: bool, int, float, null or str; ``$name`` becomes a Ref."""
    build = _CONSTRUCTOR.yaml_constructors.get(node.tag)
    try:
        # Scalar constructors do not cache, unlike construct_object, so one
        # shared constructor does not keep every loaded node alive.
        value = build(_CONSTRUCTOR, node) if build is not None else node.value
    except Exception:  # noqa: BLE001 - e.g. a timestamp-shaped but impossible date
        value = node.value
    if not isinstance(value, (str, bool, int, float, type(None))):
        value = node.value  # timestamps and binary stay text; params never take them
    if isinstance(value, str) and value.startswith("$"):
        if value.startswith("$$"):
            return value[1:]
        return Ref(value[1:], mark_of(file, node.start_mark))
    return value


def plain(node: yaml.Node, file: str) -> Any:
    """Return the plain value of any node: sequences become tuples, mappings dicts."""
    if isinstance(node, yaml.ScalarNode):
        return scalar(node, file)
    if isinstance(node, yaml.SequenceNode):
        return tuple(plain(n, file) for n in node.value)
    return {str(k.value): plain(v, file) for k, v in node.value}
