"""phasesync: human-clock-anchored reference synchronization for exoskeleton gait, from Python.

The same C++ code the firmware runs (include/phasesync/), bound with pybind11 (docs/python.md).
Double precision at the top level, single precision in ``phasesync.f32``::

    import phasesync
    bank = phasesync.MotionBank.paper(phasesync.default_gait_csv())
    sync = phasesync.Synchronizer(bank, phasesync.SynchronizerConfig(phasesync.RateRule.HCA))
    out = sync.step(phasesync.SynchronizerInput(human_phase_cycles=0.1))

A rejected input raises ``phasesync.RejectedInput`` (a ``ValueError``) and changes nothing;
``BatchedSynchronizer`` returns per-environment result codes instead.
"""

import os as _os

from . import _core
from ._core import *  # noqa: F401,F403
from ._core import RejectedInput, f32  # noqa: F401

__version__ = _core.__version__


def data_dir():
    """The shipped data directory: $PHASESYNC_DATA_DIR, else PREFIX/share/phasesync/data next to
    an installed package (PREFIX/lib/python3.X/site-packages/phasesync), else the source tree's
    data/ (build tree), else the configured install prefix's."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    relative = _os.path.join(here, "..", "..", "..", "..", "share", "phasesync", "data")
    for candidate in (_os.environ.get("PHASESYNC_DATA_DIR"), _os.path.normpath(relative),
                      _core.SOURCE_DATA_DIR, _core.INSTALL_DATA_DIR):
        if candidate and _os.path.isfile(_os.path.join(candidate, "nominal_gait_fukuchi2018.csv")):
            return candidate
    raise FileNotFoundError("phasesync data directory not found; set PHASESYNC_DATA_DIR")


def default_gait_csv():
    """The shipped source gait (Fukuchi et al. 2018) the paper's bank is built from."""
    return _os.path.join(data_dir(), "nominal_gait_fukuchi2018.csv")
