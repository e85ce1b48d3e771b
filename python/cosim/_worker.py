"""The worker processes of a study run from Python: ``python -m cosim._worker plant ...``
and ``python -m cosim._worker controller``, started by the coordinator as the ``cosim``
executable starts ``cosim plant ...`` and ``cosim controller`` (the same code)."""

import sys

from cosim import _native

if __name__ == "__main__":
    sys.exit(_native.worker(sys.argv[1:]))
