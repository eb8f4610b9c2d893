"""`ttwr-mj controllers`, as a script: `python scripts/controllers.py --help` lists its
options."""

import sys

from ttwr_mj.cli import main

if __name__ == "__main__":
    sys.exit(main(["controllers", *sys.argv[1:]]))
