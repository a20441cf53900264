"""``python -m frbenv.cli``: the ``frb`` command."""
import sys

from frbenv.cli.main import main

sys.exit(main())
