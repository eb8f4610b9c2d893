"""`ttwr-mj validate`, as a script: `python scripts/validate.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["validate", *sys.argv[1:]]))
