"""`ttwr-mj monte-carlo`, as a script: `python scripts/monte_carlo.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["monte-carlo", *sys.argv[1:]]))
