"""The bundle's program: the same entry point as the `stickanimator` console command."""

import sys

from stickanimator.__main__ import main

if __name__ == "__main__":
    sys.exit(main())
