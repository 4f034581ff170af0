"""The old path of :mod:`lmpnet.store.records` (and :class:`~lmpnet.store.Realization`), kept
working: ``from lmpnet.records import relaxed_to_record`` is ``from lmpnet.store.records import
relaxed_to_record``. New code imports from :mod:`lmpnet.store.records`."""

from lmpnet.store import records as _records
from lmpnet.store.realization import Realization
from lmpnet.store.records import *  # noqa: F403  (every public name, __all__ below)

__all__ = ["Realization", *_records.__all__]
