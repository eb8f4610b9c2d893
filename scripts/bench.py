"""`ttwr-mj bench`, as a script: `python scripts/bench.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
