"""Safe XML reading with positions: elements keep the file, line and column they start at.

BehaviorTree.CPP files are small and trusted no more than any user input: DOCTYPE declarations
(and with them every entity definition, the billion-laughs attack and external entities) are
refused the moment the parser meets them, and a file larger than the configured limit is not
read at all. Attributes stay plain strings; nothing in a file is ever evaluated.

Written over the standard library's expat rather than ElementTree (or defusedxml, which wraps it)
because those drop element columns, and every message of the loader names file:line:column.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from autotrans.errors import InputError, where


@dataclass
class Element:
    """One XML element with its position."""

    tag: str
    attrs: dict[str, str]
    file: Path
    line: int
    column: int
    children: list[Element] = field(default_factory=list)
    text: str = ""
    #: the text of the XML comment just before this element, if any.
    comment: str = ""

    @property
    def place(self) -> str:
        """``file:line:column`` of the element's start."""
        return where(str(self.file), self.line, self.column)


class _Refused(Exception):
    def __init__(self, message: str, line: int, column: int):
        super().__init__(message)
        self.line = line
        self.column = column


def parse_file(path: Path, max_bytes: int) -> Element:
    """Parse an XML file into an :class:`Element` tree.

    Raises:
        InputError: unreadable, too large, malformed, or carrying a DOCTYPE/entity.
    """
    try:
        size = path.stat().st_size
    except OSError as error:
        raise InputError(f"{path}: cannot read the tree file ({error.strerror}); check the path") from None
    if size > max_bytes:
        raise InputError(
            f"{path}: {size} bytes is larger than the {max_bytes}-byte limit for tree files; "
            f"split it with <include> or raise engine.max_tree_file_bytes"
        )
    try:
        data = path.read_bytes()
    except OSError as error:
        raise InputError(f"{path}: cannot read the tree file ({error.strerror})") from None
    return parse_bytes(data, path)


def parse_bytes(data: bytes, path: Path) -> Element:
    """Parse XML bytes (named ``path`` in messages) into an :class:`Element` tree."""
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    pending_comment: list[str] = []

    def position() -> tuple[int, int]:
        return parser.CurrentLineNumber, parser.CurrentColumnNumber + 1

    def refuse_doctype(*_args: object) -> None:
        line, column = position()
        raise _Refused(
            "DOCTYPE declarations are not accepted in tree files (no DTDs, no entities); "
            "remove the <!DOCTYPE ...> block",
            line,
            column,
        )

    def refuse_entity(*_args: object) -> None:
        line, column = position()
        raise _Refused("entity declarations are not accepted in tree files; remove them", line, column)

    def refuse_external_entity(*_args: object) -> int:
        refuse_entity()
        return 0  # never reached: expat's handler type wants a status

    def start(tag: str, attrs: dict[str, str]) -> None:
        line, column = position()
        element = Element(tag, dict(attrs), path, line, column, comment=" ".join(pending_comment).strip())
        pending_comment.clear()
        if stack:
            stack[-1].children.append(element)
        else:
            roots.append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        pending_comment.clear()
        stack.pop()

    def characters(text: str) -> None:
        if stack:
            stack[-1].text += text

    def comment(text: str) -> None:
        pending_comment.append(text.strip())

    parser.StartDoctypeDeclHandler = refuse_doctype
    parser.EntityDeclHandler = refuse_entity
    parser.UnparsedEntityDeclHandler = refuse_entity
    parser.ExternalEntityRefHandler = refuse_external_entity
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = characters
    parser.CommentHandler = comment
    try:
        parser.Parse(data, True)
    except _Refused as refused:
        raise InputError(f"{where(str(path), refused.line, refused.column)}: {refused}") from None
    except expat.ExpatError as error:
        raise InputError(
            f"{where(str(path), error.lineno, error.offset + 1)}: malformed XML: {expat.ErrorString(error.code)}"
        ) from None
    if not roots:
        raise InputError(f'{path}: the file holds no XML element; a tree file starts with <root BTCPP_format="4">')
    return roots[0]
