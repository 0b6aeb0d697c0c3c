"""The one exception users can cause by handing Vantage a bad file.

The CLI prints `str(error)` and exits with code 2, so the message must be a single line that names
the file, the field and what to do about it.
"""

from __future__ import annotations

__all__ = ["VantageInputError"]


def _one_line(text: str) -> str:
    return " ".join(text.split())


class VantageInputError(ValueError):
    """Bad input a user can fix: `<file>: <field>: <problem> (<hint>)`.

    Attributes:
        file: The file the input came from, or None for in-memory data.
        field: A JSON-path-like location, e.g. `paths[3].start[1]`; `(file)` for problems with the
            file itself and `(top level)` for the document as a whole.
        problem: What is wrong, in the user's words.
        hint: How to fix it, or None.
    """

    def __init__(self, file: str | None, field: str, problem: str, hint: str | None = None):
        # Passing every attribute to ValueError keeps the exception picklable (multiprocessing).
        super().__init__(file, field, problem, hint)
        self.file = file
        self.field = field
        self.problem = problem
        self.hint = hint

    def __str__(self) -> str:
        parts = (
            [self.field, self.problem]
            if self.file is None
            else [self.file, self.field, self.problem]
        )
        message = ": ".join(_one_line(str(p)) for p in parts)
        if self.hint:
            message += f" ({_one_line(self.hint)})"
        return message

    def with_file(self, file: str | None) -> VantageInputError:
        """The same error attributed to `file` (readers of in-memory data learn the name late)."""
        return VantageInputError(file, self.field, self.problem, self.hint)
