from ..errors import GearSimError


class RecordingError(GearSimError):
    """A recording cannot be written or read; the message names the file and why."""
