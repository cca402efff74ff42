"""The named trees: the BT.CPP files on the tree search path, and how a name on the command line finds one.

The tree search path is, in order: the folders given with ``--trees DIR`` (in the order given),
the folders of ``AUTOTRANS_TREES`` (separated by ``os.pathsep``), ``./trees`` when the current
folder has one, and the trees installed with the package. A name is looked up folder by folder,
so a user's edited copy of a tree (in ``./trees`` or a ``--trees`` folder) wins over the installed
one; a tree ID or file stem found in two folders is reported, naming the one that wins.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from autotrans.errors import InputError
from autotrans.package_data import trees_dir

if TYPE_CHECKING:  # the loader (py_trees, numpy) is imported only when a tree file is read
    from autotrans.config import EngineConfig
    from autotrans.engine.loader import TreeDocument
    from autotrans.engine.registry import Registry

TREES_VARIABLE = "AUTOTRANS_TREES"


@dataclass(frozen=True)
class TreeFolder:
    """One folder of the tree search path, and why it is on it (``--trees``, ``AUTOTRANS_TREES``, ...)."""

    path: Path
    origin: str


@dataclass(frozen=True)
class NamedTree:
    """One tree of a file on the tree search path."""

    tree_id: str
    file: Path
    description: str
    main: bool
    origin: str = "installed"


def tree_search_path(
    extra: Sequence[str | Path] = (), environ: Mapping[str, str] | None = None, cwd: Path | None = None
) -> list[TreeFolder]:
    """The folders named trees are looked up in, first match first.

    Args:
        extra: the ``--trees`` folders, in the order given.
        environ: where ``AUTOTRANS_TREES`` is read (default: the process environment).
        cwd: the folder whose ``trees/`` is used when present (default: the current folder).

    Raises:
        InputError: when a ``--trees`` or ``AUTOTRANS_TREES`` entry is not a folder.
    """
    environ = os.environ if environ is None else environ
    candidates: list[TreeFolder] = [TreeFolder(Path(folder), "--trees") for folder in extra]
    problems = [
        f"--trees {folder.path}: no such folder; give a folder of tree files"
        for folder in candidates
        if not folder.path.is_dir()
    ]
    for entry in environ.get(TREES_VARIABLE, "").split(os.pathsep):
        if entry.strip():
            if not Path(entry).is_dir():
                problems.append(f"{TREES_VARIABLE}: {entry} is not a folder; fix or remove that entry")
            candidates.append(TreeFolder(Path(entry), TREES_VARIABLE))
    if problems:
        raise InputError(problems)
    local = (cwd or Path.cwd()) / "trees"
    if local.is_dir():
        candidates.append(TreeFolder(local, "./trees"))
    candidates.append(TreeFolder(trees_dir(), "installed"))
    unique: list[TreeFolder] = []
    seen: set[Path] = set()
    for folder in candidates:  # the same folder twice (./trees of a checkout is the installed one) counts once
        resolved = folder.path.resolve()
        if resolved not in seen:
            seen.add(resolved)
            unique.append(folder)
    return unique


def _folders(folders: Sequence[TreeFolder] | None) -> Sequence[TreeFolder]:
    return tree_search_path() if folders is None else folders


def tree_files(folders: Sequence[TreeFolder] | None = None) -> list[Path]:
    """The tree files of every folder on the search path (each folder's sorted), first folder first."""
    return [file for folder in _folders(folders) for file in sorted(folder.path.glob("*.xml"))]


def named_trees(
    registry: Registry | None = None, config: EngineConfig | None = None, folders: Sequence[TreeFolder] | None = None
) -> tuple[list[NamedTree], list[str]]:
    """Every tree of every file on the search path, and the problems found.

    Problems are files that do not load, and tree IDs or file stems defined in more than one
    folder (the first on the search path wins; both are listed, the shadowed one is never run).
    """
    from autotrans.engine.loader import read_document

    found: list[NamedTree] = []
    problems: list[str] = []
    first_file: dict[str, tuple[Path, str]] = {}
    for folder in _folders(folders):
        for file in sorted(folder.path.glob("*.xml")):
            if file.stem in first_file:
                stem_winner, stem_origin = first_file[file.stem]
                problems.append(_shadowed(f"file name {file.stem}", file, folder.origin, stem_winner, stem_origin))
            else:
                first_file[file.stem] = (file, folder.origin)
            try:
                document = read_document(file, registry, config)
            except InputError as error:
                problems.extend(error.problems)
                continue
            main = _main_or_none(document)
            for tree_id, tree in sorted(document.trees.items()):
                if tree.element.file == file:
                    found.append(NamedTree(tree_id, file, tree.description, tree_id == main, folder.origin))
    first_tree: dict[str, NamedTree] = {}
    for named in found:
        earlier = first_tree.setdefault(named.tree_id, named)
        if earlier is named:
            continue
        if earlier.file.parent.resolve() == named.file.parent.resolve():
            problems.append(
                f"{named.file}: tree ID {named.tree_id} is also defined in {earlier.file}; "
                f"`autotrans run {named.tree_id}` runs the one in {earlier.file.name} (first by file name); "
                "rename one of them"
            )
        else:
            what = f"tree ID {named.tree_id}"
            problems.append(_shadowed(what, named.file, named.origin, earlier.file, earlier.origin))
    return found, problems


def _shadowed(what: str, loser: Path, loser_origin: str, winner: Path, winner_origin: str) -> str:
    return (
        f"{loser}: {what} is also defined in {winner}, which wins ({winner_origin} comes before "
        f"{loser_origin} on the tree search path); rename one of them to use both"
    )


def _main_or_none(document: TreeDocument) -> str | None:
    from autotrans.engine.loader import choose_main

    try:
        return choose_main(document)
    except InputError:
        return None


def resolve(
    name: str,
    registry: Registry | None = None,
    config: EngineConfig | None = None,
    folders: Sequence[TreeFolder] | None = None,
) -> tuple[Path, str | None]:
    """Find what ``name`` means: a path to an XML file, else a file stem or a tree ID on the search path.

    Each folder of the search path is tried in turn (a file stem, then a tree ID in its files);
    the first match wins.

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
    search = _folders(folders)
    for folder in search:
        by_stem = folder.path / f"{name}.xml"
        if by_stem.is_file():
            return by_stem, None
        trees, _ = named_trees(registry, config, [folder])
        for tree in trees:
            if tree.tree_id == name:
                return tree.file, tree.tree_id
    trees, _ = named_trees(registry, config, search)
    known = ", ".join(sorted({t.tree_id for t in trees} | {f.stem for f in tree_files(search)})) or "none yet"
    places = ", ".join(str(folder.path) for folder in search)
    raise InputError(
        f"{name}: not a tree file, nor a named tree in {places} (named trees: {known}); `autotrans list` shows them"
    )
