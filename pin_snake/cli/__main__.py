"""``python -m pin_snake.cli``."""

import sys

from . import main

sys.exit(main())
