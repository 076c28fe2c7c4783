"""``python -m meshlab_smooth ...`` is the ``meshlab-smooth`` command."""

import sys

from meshlab_smooth.cli.main import main

sys.exit(main())
