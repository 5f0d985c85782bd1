"""``python -m groundstation.cli``: dolphin-gcs."""

import sys

from groundstation.cli import main

sys.exit(main())
