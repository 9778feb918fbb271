"""`python -m stickanimator` and the `stickanimator` console command."""

import sys

VERSION_FLAGS = ("--version", "-V")


def main() -> int:
    argv = sys.argv[1:]
    if argv and argv[0] in VERSION_FLAGS:
        # answered before the command line, Qt or the engine are imported: no display needed
        from . import __version__

        print(f"stickanimator {__version__}")
        return 0
    from .cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
