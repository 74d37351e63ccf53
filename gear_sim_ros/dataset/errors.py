"""The dataset's error type."""

from __future__ import annotations

from ..errors import GearSimError


class DatasetError(GearSimError, ValueError):
    """A bad spec, an unusable output folder, too little disk space: one line."""
