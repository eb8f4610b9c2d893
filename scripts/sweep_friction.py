"""`ttwr-mj sweep`, as a script: `python scripts/sweep_friction.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["sweep", *sys.argv[1:]]))
