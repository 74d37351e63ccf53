"""The live view (Foxglove WebSocket): :mod:`.live`. Its defaults are here, where the
command line's help reads them without loading the view."""

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
DEFAULT_CHANNEL = "pinion_y"
