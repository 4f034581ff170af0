"""The old path of :mod:`lmpnet.store.records` (and :class:`~lmpnet.store.Realization`), kept
working: ``from lmpnet.records import relaxed_to_record`` is ``from lmpnet.store.records import
relaxed_to_record``. New code imports from :mod:`lmpnet.store.records`."""

from lmpnet.store.realization import Realization
from lmpnet.store.records import (
    LONG_TEXT,
    PER_BOND,
    mapping_to_record,
    modulus_to_record,
    network_from_mapping,
    network_to_mapping,
    network_to_record,
    ranking_to_mapping,
    record_to_arrays,
    record_to_mapping,
    record_to_network,
    record_to_relaxed,
    relaxed_from_mapping,
    relaxed_to_mapping,
    relaxed_to_record,
    stage_network,
    summary_to_mapping,
)

__all__ = [
    "LONG_TEXT",
    "PER_BOND",
    "Realization",
    "mapping_to_record",
    "modulus_to_record",
    "network_from_mapping",
    "network_to_mapping",
    "network_to_record",
    "ranking_to_mapping",
    "record_to_arrays",
    "record_to_mapping",
    "record_to_network",
    "record_to_relaxed",
    "relaxed_from_mapping",
    "relaxed_to_mapping",
    "relaxed_to_record",
    "stage_network",
    "summary_to_mapping",
]
