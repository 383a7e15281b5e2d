"""``python -m spherebot_mj.cli``: the same as the ``spherebot-mj`` command."""

import sys

from .main import main

sys.exit(main())
