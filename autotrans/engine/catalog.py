"""The named trees: the BT.CPP files in ``trees/`` and how a name on the command line finds one."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from autotrans.config import EngineConfig
from autotrans.engine.loader import TreeDocument, choose_main, read_document
from autotrans.engine.registry import Registry
from autotrans.errors import InputError
from autotrans.resources import trees_dir


@dataclass(frozen=True)
class NamedTree:
    """One tree of a file in ``trees/``."""

    tree_id: str
    file: Path
    description: str
    main: bool


def tree_files(folder: Path | None = None) -> list[Path]:
    """The tree files of ``trees/`` (or ``folder``), sorted."""
    return sorted((folder or trees_dir()).glob("*.xml"))


def named_trees(
    registry: Registry | None = None, config: EngineConfig | None = None, folder: Path | None = None
) -> tuple[list[NamedTree], list[str]]:
    """Every tree of every file in ``trees/``, and the problems of files that do not load."""
    found: list[NamedTree] = []
    problems: list[str] = []
    for file in tree_files(folder):
        try:
            document = read_document(file, registry, config)
        except InputError as error:
            problems.extend(error.problems)
            continue
        main = _main_or_none(document)
        for tree_id, tree in sorted(document.trees.items()):
            if tree.element.file == file:
                found.append(NamedTree(tree_id, file, tree.description, tree_id == main))
    return found, problems


def _main_or_none(document: TreeDocument) -> str | None:
    try:
        return choose_main(document)
    except InputError:
        return None


def resolve(
    name: str, registry: Registry | None = None, config: EngineConfig | None = None, folder: Path | None = None
) -> tuple[Path, str | None]:
    """Find what ``name`` means: a path to an XML file, a file stem in ``trees/``, or a tree ID there.

    Returns:
        The file, and the tree ID when the name was a tree ID (None means the file's main tree).

    Raises:
        InputError: when nothing matches.
    """
    path = Path(name)
    if path.suffix.lower() == ".xml" or path.exists():
        if not path.is_file():
            raise InputError(f"{name}: no such tree file; check the path, or run `autotrans list` for named trees")
        return path, None
    folder = folder or trees_dir()
    by_stem = folder / f"{name}.xml"
    if by_stem.is_file():
        return by_stem, None
    trees, _ = named_trees(registry, config, folder)
    for tree in trees:
        if tree.tree_id == name:
            return tree.file, tree.tree_id
    known = ", ".join(sorted({t.tree_id for t in trees} | {f.stem for f in tree_files(folder)})) or "none yet"
    raise InputError(
        f"{name}: not a tree file, nor a named tree in {folder} (named trees: {known}); `autotrans list` shows them"
    )
