"""`ttwr-mj render`, as a script: `python scripts/render.py --help` lists its options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["render", *sys.argv[1:]]))
