"""Body records in and out of many pymunk spaces, and their steps, with one C call each.

Robots that can touch get a pymunk space per individual (bit-identity, see
:meth:`~.tasks.NeatoProblem.space_size`), so a line-up batch of 100 individuals is
100 spaces of 9 bodies. At that size pymunk's Python wrappers cost three times the
engine work: ``Space.step`` checks bodies, flips lock flags and empties add/remove
queues and post-step callbacks; every ``pymunk.batch`` call builds a cffi struct and
looks enum values up. :class:`SpaceBatch` makes exactly the C calls those wrappers
make -- ``cpSpaceStep``, and ``cpSpaceEachBody`` with ``pymunk.batch``'s own record
iterators -- with the records' C descriptors built once, so the numbers are bit for
bit those of the public calls (``direct=False`` runs the public calls;
``tests/test_neato.py`` compares the two). Nothing here adds, removes or calls back
during a step, which is all the skipped wrapper work is for.
"""

from __future__ import annotations

import time

import numpy as np
import pymunk
import pymunk.batch as pb

try:  # pymunk's private cffi handles, the ones pymunk.batch itself calls through
    from pymunk._chipmunk import ffi, lib

    _SET_ITERATOR = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
    _GET_ITERATOR = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
    DIRECT_CALLS = True
except (ImportError, AttributeError):  # a pymunk that moved them: the public calls, same bits, slower
    DIRECT_CALLS = False
_PAD = 4  # floats past the last record: pymunk's record push grows its array when within 3 of the end


class SpaceBatch:
    """Set records into, step, and get records out of ``spaces``.

    ``set_records`` (total, set stride) and ``get_records`` (total, get stride) hold
    the records of every space, space after space in native body order, ``counts``
    records per space; ``set_fields`` / ``get_fields`` are their ``pymunk.batch`` fields.
    """

    def __init__(
        self,
        spaces: list[pymunk.Space],
        counts: list[int],
        set_fields: pb.BodyFields,
        set_records: np.ndarray,
        get_fields: pb.BodyFields,
        get_stride: int,
        direct: bool = True,
    ):
        self.spaces = spaces
        self.direct = direct and DIRECT_CALLS and all(hasattr(s, "_space") for s in spaces)
        self.step_seconds = 0.0  #: CPU time of the step calls (the engine limit of this workload)
        self._set_fields, self._get_fields = set_fields, get_fields
        starts = np.concatenate([[0], np.cumsum(counts)]).astype(int)
        self._bounds = list(zip(starts[:-1].tolist(), starts[1:].tolist()))
        self.set_records = set_records
        self._get_flat = np.zeros(int(starts[-1]) * get_stride + _PAD)
        self.get_records = self._get_flat[: int(starts[-1]) * get_stride].reshape(-1, get_stride)
        set_stride = set_records.shape[1]
        self._set_offsets = [a * set_stride for a, _ in self._bounds]
        self._get_offsets = [a * get_stride for a, _ in self._bounds]
        if self.direct:
            self._handles = [s._space for s in spaces]
            # one C record array over all spaces per direction; a call starts at its space's offset
            self._set_array, self._set_data = self._descriptor(set_fields, set_records.reshape(-1))
            self._get_array, self._get_data = self._descriptor(get_fields, self._get_flat)
        self._public_set: list[pb.Buffer] = []  # built on the first public call (pymunk never frees a Buffer)

    @staticmethod
    def _descriptor(fields: pb.BodyFields, flat: np.ndarray):
        # cffi-owned structs over numpy memory: freed with this object, no C allocation to leak
        view = ffi.from_buffer("cpFloat[]", flat)
        array = ffi.new("pmFloatArray *")
        array.arr = view
        array.max = len(flat)
        ints = ffi.new("pmIntArray *")  # unused (no BODY_ID field), but the iterators take one
        data = ffi.new("pmBatchedData *")
        data.fields = fields.value
        data.floatArray = array
        data.intArray = ints
        return (array, view, ints), data

    def transfer(self, dt: float, substeps: int, which: list[int] | None = None) -> None:
        """Set the records of the spaces ``which`` (default: all), step each ``substeps`` times by ``dt``, get their records."""
        which = range(len(self.spaces)) if which is None else which
        if self.direct:
            self._set_direct(which)
        else:
            if not self._public_set:
                for a, b in self._bounds:
                    self._public_set.append(pb.Buffer())
                    self._public_set[-1].set_float_buf(self.set_records[a:b].reshape(-1))
            for i in which:
                pb.set_space_bodies(self.spaces[i], self._set_fields, self._public_set[i])
        t = time.process_time()
        if self.direct:
            step, handles = lib.cpSpaceStep, self._handles
            for i in which:
                for _ in range(substeps):
                    step(handles[i], dt)
        else:
            for i in which:
                for _ in range(substeps):
                    self.spaces[i].step(dt)
        self.step_seconds += time.process_time() - t
        self.get(which)

    def _set_direct(self, which) -> None:
        handles, each, data = self._handles, lib.cpSpaceEachBody, self._set_data
        array, offsets = self._set_array[0], self._set_offsets
        for i in which:
            array.num = offsets[i]  # where this space's records start
            each(handles[i], _SET_ITERATOR, data)

    def get(self, which=None) -> None:
        """Get the records of the spaces ``which`` (default: all) into :attr:`get_records`."""
        which = range(len(self.spaces)) if which is None else which
        if self.direct:
            handles, each, data = self._handles, lib.cpSpaceEachBody, self._get_data
            array, offsets = self._get_array[0], self._get_offsets
            for i in which:
                array.num = offsets[i]
                each(handles[i], _GET_ITERATOR, data)
            return
        buf = pb.Buffer()
        for i in which:
            buf.clear()
            pb.get_space_bodies(self.spaces[i], self._get_fields, buf)
            a, b = self._bounds[i]
            self.get_records[a:b] = np.frombuffer(buf.float_buf(), dtype=float).reshape(b - a, -1)
