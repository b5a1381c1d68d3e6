"""``python -m frida_bt.bench NAME ...``: the same as ``frida-bt bench NAME ...``."""

from __future__ import annotations

import sys

from frida_bt.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
