"""``python -m lmpnet``: the ``lmpnet`` command (:mod:`lmpnet.cli`)."""

import sys

from lmpnet.cli import main

sys.exit(main())
