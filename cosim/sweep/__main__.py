"""``python -m cosim.sweep SWEEP.toml --out DIR ...``: the same as ``python -m cosim sweep ...``."""

import sys

from cosim.sweep.cli import main

# Guarded: Dask's worker processes are spawned, and spawning imports this module again as __mp_main__.
if __name__ == "__main__":
    sys.exit(main())
