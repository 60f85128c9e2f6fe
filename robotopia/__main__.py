"""``python -m robotopia ...`` is the ``robotopia`` command."""

import sys

from robotopia.cli import main

sys.exit(main())
