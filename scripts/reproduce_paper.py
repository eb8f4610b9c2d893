"""`ttwr-mj reproduce`, as a script: `python scripts/reproduce_paper.py --help` lists its
options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["reproduce", *sys.argv[1:]]))
