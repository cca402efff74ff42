"""``python -m autotrans``, and the ``autotrans`` command's entry point.

:func:`entry` notes Ctrl-C (:mod:`autotrans.interrupts`) before it imports the command line, so
an interrupt even while Python loads autotrans ends as every other one does: one line and exit
status 130, no traceback.
"""

import sys

from autotrans.interrupts import INTERRUPTS


def entry() -> int:
    """Import and run the command line; returns the exit status."""
    with INTERRUPTS.installed():
        try:
            from autotrans.cli import main
        except BaseException:
            if not INTERRUPTS.seen:
                raise
            print("autotrans: interrupted", file=sys.stderr)
            return 130
        return main()


if __name__ == "__main__":
    sys.exit(entry())
