"""``python -m pijax.runner ...``: the same as ``pijax-run ...``."""

from pijax.runner.run import main

if __name__ == "__main__":
    main()
