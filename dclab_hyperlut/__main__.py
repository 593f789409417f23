"""``python -m dclab_hyperlut`` is the ``dclab-hyperlut`` command"""
import sys

from .cli import main

sys.exit(main())
