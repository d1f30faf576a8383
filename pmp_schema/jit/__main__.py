"""``python -m pmp_schema.jit QUEUE``: the background compiler (see :mod:`pmp_schema.jit.compiler`)."""

import sys
from pathlib import Path

from pmp_schema.jit.compiler import compile_queue

if __name__ == "__main__":
    sys.exit(compile_queue(Path(sys.argv[1])))
