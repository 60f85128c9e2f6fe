#!/usr/bin/env python3
"""``python launch.py ...`` is ``robotopia ...`` from a source checkout (see ``robotopia --help``)."""

import sys

from robotopia.cli import main

if __name__ == "__main__":
    sys.exit(main())
