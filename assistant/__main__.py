"""``python -m assistant`` is the ``wheeltec-assistant`` command."""
import sys

from .cli import main

sys.exit(main())
