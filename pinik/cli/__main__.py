"""``python -m pinik.cli``: the pinik command."""

import sys

from pinik.cli.main import main

sys.exit(main())
