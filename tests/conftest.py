import os
import sys

# The tests import their wire builders as a plain module, next to them.
sys.path.insert(0, os.path.dirname(__file__))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
