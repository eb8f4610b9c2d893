"""`ttwr-mj optimal-mu`, as a script: `python scripts/optimal_mu.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["optimal-mu", *sys.argv[1:]]))
