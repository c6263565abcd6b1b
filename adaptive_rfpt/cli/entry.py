"""The console script ``adaptive-rfpt``: :func:`main` imports the command line
inside a guard, so Ctrl-C during the start-up imports ends quietly (exit 130)
instead of printing a ``KeyboardInterrupt`` traceback."""

import sys


def main() -> int:
    try:
        from .app import main as app_main
    except KeyboardInterrupt:
        print("adaptive-rfpt: interrupted", file=sys.stderr)
        return 130
    return app_main()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
