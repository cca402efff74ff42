"""Errors that reach the user as one clear line each (exit status 2).

Every problem with what a user hands us (a tree file, a config value, a point-cloud file, a pick
point) is an :class:`InputError`. Its message names the place (``file:line:column`` when there is
one), the problem and the fix. Loaders that can find several problems at once collect them and
raise one :class:`InputError` holding them all, so the user fixes everything in one go.
"""

from __future__ import annotations

from collections.abc import Iterable


class InputError(Exception):
    """Bad input from the user: refused before anything runs.

    Args:
        problems: one line per problem, each naming place, problem and fix.
    """

    def __init__(self, problems: str | Iterable[str]):
        self.problems: list[str] = [problems] if isinstance(problems, str) else list(problems)
        if not self.problems:
            raise ValueError("an InputError needs at least one problem")
        super().__init__("\n".join(self.problems))


class OutputError(InputError):
    """An output path that cannot be written (a folder named as a file, a file under a file, no permission).

    A kind of :class:`InputError`: the path is the user's input, so it is one line and exit status 2.
    """


def where(file: str, line: int | None = None, column: int | None = None) -> str:
    """Format a place as ``file:line:column`` (the parts that are known)."""
    parts = [str(file)]
    if line is not None:
        parts.append(str(line))
        if column is not None:
            parts.append(str(column))
    return ":".join(parts)
