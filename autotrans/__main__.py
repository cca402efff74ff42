"""``python -m autotrans``: the same as the ``autotrans`` command."""

import sys

from autotrans.cli import main

sys.exit(main())
