"""The argument parser of every ``gear-sim`` command (base layer: no rclpy, no numpy).

argparse reports a bad argument with a usage block and then the error; the
package's promise for bad input is one line naming the value and what is
allowed, and exit 2. :class:`OneLineParser` keeps argparse's checks and its
``--help`` and prints only ``PROG: error: MESSAGE``.
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

#: exit code of bad input (argparse's own, and every command's)
BAD_INPUT = 2


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line: ``PROG: error: MESSAGE``; its
    subparsers are OneLineParsers too (argparse makes them of the parent's class)."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {' '.join(message.split())}\n")
        raise SystemExit(BAD_INPUT)
