"""``python -m lfd_ds`` runs the ``lfd-ds`` command line."""

import sys

from lfd_ds.cli import main

sys.exit(main())
