"""``python -m trum_ros.cli``: the ``trum`` command."""

import sys

from trum_ros.cli import main

sys.exit(main())
