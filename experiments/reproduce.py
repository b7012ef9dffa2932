"""``python -m pijax.experiments.reproduce``: the older name of
``python -m pijax.experiments.repro`` (same arguments), kept because the
committed ``results/`` and ``configs/`` comments name it.

The study itself is the package :mod:`pijax.experiments.repro`.
"""

from __future__ import annotations

import sys

from pijax.experiments.repro.__main__ import main

if __name__ == "__main__":
    sys.exit(main())
