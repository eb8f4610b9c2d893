"""`ttwr-mj simulate`, as a script: `python scripts/simulate.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["simulate", *sys.argv[1:]]))
