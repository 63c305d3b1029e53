"""Perception errors: one class per kind of bad input, each message saying what to do.

All derive from :class:`PerceptionError` (a ``ValueError``), so the CLI reports them as user
errors with exit code 2 and callers can catch the whole family at once.
"""

from __future__ import annotations


class PerceptionError(ValueError):
    """Base class of every error perception raises on bad input."""


class EmptyDepthError(PerceptionError):
    """The depth image has no valid pixel (all NaN, inf, zero, negative or beyond max_depth)."""


class NoTableError(PerceptionError):
    """The classical segmenter found no horizontal support plane in the camera's view."""


class ObjectNotFoundError(PerceptionError):
    """A requested object name matched nothing in the scene or in the image.

    ``names`` holds the object names that could not be grounded.
    """

    def __init__(self, message: str, names: list[str] | tuple[str, ...] = ()):
        super().__init__(message)
        self.names = tuple(names)


class CheckpointError(PerceptionError):
    """A learned component (SAM, DINOv2) was selected without a usable local checkpoint."""
