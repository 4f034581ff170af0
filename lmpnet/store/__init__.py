"""The results store: one HDF5 file per run, one group per realization, with provenance.

::

    from lmpnet.store import Store, realization_key
    from lmpnet.store.records import relaxed_to_record

    store = Store.create("run.h5", scene_text, {"seeds": seeds}, exist_ok=True)
    for seed in seeds:
        key = realization_key(seed)                     # "seed_00003"
        if key in store:                                # resume: skip what is committed
            continue
        try:
            arrays, attrs = relaxed_to_record(lmpnet.relax(lmpnet.make_network("I", seed=seed)))
        except Exception as error:                      # recorded; the others go on
            store.write_failure(key, error, {"seed": seed})
        else:
            store.write_realization(key, arrays, {**attrs, "seed": seed})
    store.consolidate()                                 # run.h5, readable with h5py alone

The package, from the files up: :mod:`~lmpnet.store.hdf5` (values as HDF5 attributes,
``(arrays, attrs)`` trees, atomic writes), :mod:`~lmpnet.store.provenance` (versions, host,
time), :mod:`~lmpnet.store.layout` (keys, where parts go), :mod:`~lmpnet.store.repair` (moving
unreadable files aside), :mod:`~lmpnet.store.records` (networks, relaxed states, moduli and
summaries as records: one layout per object), :mod:`~lmpnet.store.realization` (a record read
back) and :mod:`~lmpnet.store.store` (:class:`Store`: parts, consolidation, repair). The design,
the file layout and how to read a store with h5py alone: ``docs/store.md``.
"""

from lmpnet.store.hdf5 import FORMAT, FORMAT_VERSION
from lmpnet.store.layout import realization_key
from lmpnet.store.provenance import environment, lammps_version
from lmpnet.store.realization import Realization
from lmpnet.store.store import Store

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "Realization",
    "Store",
    "environment",
    "lammps_version",
    "realization_key",
]
