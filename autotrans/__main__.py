"""``python -m autotrans``, and the ``autotrans`` command's entry point.

:func:`entry` imports the command line inside its own guard, so a Ctrl-C even while Python loads
autotrans ends as every other interrupt does: one line and exit status 130, no traceback.
"""

import sys


def entry() -> int:
    """Import and run the command line; returns the exit status."""
    try:
        from autotrans.cli import main
    except KeyboardInterrupt:
        print("autotrans: interrupted", file=sys.stderr)
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(entry())
