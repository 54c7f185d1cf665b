"""pyyeti's Nastran modules, imported without their side effect on numpy.

``pyyeti.nastran.n2p`` calls ``numpy.set_printoptions(legacy="1.13")`` when it is imported
(pyyeti 1.4.7, n2p.py line 36), which would change how every array and numpy scalar of the
project prints after the first import.  :func:`nastran` imports the modules and restores the
caller's print options."""
from __future__ import annotations

import numpy as np


def nastran():
    """``(bulk, op2, op4)`` of ``pyyeti.nastran`` with numpy's print options left as they were."""
    opts = np.get_printoptions()
    try:
        from pyyeti.nastran import bulk, op2, op4
    finally:
        np.set_printoptions(**opts)
    return bulk, op2, op4
