"""Errors a user can cause in video analysis and trajectory import.

Each is a ValueError whose message is one line naming the file and the field, fit to show as-is in
the CLI (exit 2) or as a UI notification.
"""

from __future__ import annotations

__all__ = [
    "AnalysisCancelled",
    "CalibrationError",
    "TrackFileError",
    "VideoError",
    "VideoTooLargeError",
]


def _where(file: str | None, field: str | None) -> str:
    parts = [p for p in (file, field) if p]
    return ": ".join(parts) + ": " if parts else ""


class _LocatedError(ValueError):
    """A ValueError that knows which file and field it is about."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.file = file
        self.field = field
        self.reason = message
        super().__init__(_where(file, field) + message)

    def located(self, file: str | None) -> _LocatedError:
        """The same error with `file` filled in (readers of in-memory data do not know the name)."""
        if self.file or not file:
            return self
        return type(self)(self.reason, file=file, field=self.field)


class CalibrationError(_LocatedError):
    """The calibration is missing, malformed, degenerate, mirrored or implausible."""


class TrackFileError(_LocatedError):
    """A trajectory file (ETH, UCY, MOT) cannot be read."""


class VideoError(_LocatedError):
    """The video cannot be opened or decoded."""


class VideoTooLargeError(VideoError):
    """The video is over the upload size limit."""


def unreadable(exc: OSError) -> str:
    """The problem with a file that could not be read, in the words the other readers use."""
    return (
        "file not found" if isinstance(exc, FileNotFoundError) else f"cannot read ({exc.strerror})"
    )


class AnalysisCancelled(Exception):  # noqa: N818 - a signal, not an error
    """`should_cancel()` returned True; raised so that no half result is mistaken for a full one."""


MAX_VIDEO_BYTES = 500 * 1024 * 1024  # the app's upload limit (viser uploads arrive whole in memory)
