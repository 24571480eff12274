"""Shared library of the executable book on guaranteed fault diagnosis and fault-tolerant control.

One subpackage per subject of the book (``sets``, ``fdi``, ``governor``, ``mpcc``, ``ncs``, ``arm``,
``smc``, ``replanning``, ``learning``, shared ``control`` primitives) and the machinery apart
(``book``); each module holds one idea, and chapters import them and stay readable.
"""

__version__ = "0.1.0"
