"""The two caches of ResetLab: by content (:class:`LRU`) and by object (:class:`PerObject`).

- :class:`LRU` maps a hashable key (e.g. a system's :attr:`~resetlab.core.blocks.ResetStateSpace.content_key`) to a
  value, keeping the most recently used within ``size`` entries and its share of :data:`CACHE_BYTES`: two equal
  systems compiled apart share what is stored under their content, and the oldest entries go first.
- :class:`PerObject` keeps a value derived from one live object (keyed by identity, :class:`weakref.WeakKeyDictionary`)
  and drops it with the object: what is derived from an immutable system is computed once per system.

Both are thread-safe: the API evaluates requests on worker threads.
"""

from __future__ import annotations

import sys
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

import numpy as np

K = TypeVar("K")
V = TypeVar("V")

#: The memory all of the server's caches may hold together; each :class:`LRU` takes a share of it (``share``): the
#: response cache of identical POSTs and the analyses 3/8 each, the compiled controllers, the decompositions and
#: grid responses of the describing functions and the simulations' hidden-state bases 1/16 each.
CACHE_BYTES = 512 * 1024 * 1024


def approx_bytes(value: Any, _seen: set[int] | None = None) -> int:
    """The memory ``value`` holds, roughly: arrays by ``nbytes``, bytes by length, containers, dataclasses and
    objects by their parts (each object counted once), anything else by ``sys.getsizeof``."""
    seen = _seen if _seen is not None else set()
    if id(value) in seen:
        return 0
    seen.add(id(value))
    if isinstance(value, np.ndarray):
        return value.nbytes + 112
    if isinstance(value, bytes | bytearray | str):
        return sys.getsizeof(value)
    # containers are weighed from a snapshot (taken in one step under the interpreter lock): a value may share
    # objects whose caches other threads fill meanwhile (a compiled controller's systems)
    if isinstance(value, dict):
        items = list(value.items())
        return sys.getsizeof(value) + sum(approx_bytes(k, seen) + approx_bytes(v, seen) for k, v in items)
    if isinstance(value, list | tuple | set | frozenset):
        return sys.getsizeof(value) + sum(approx_bytes(v, seen) for v in tuple(value))
    parts = getattr(value, "__dict__", None)
    if parts is not None:
        return sys.getsizeof(value) + approx_bytes(parts, seen)
    return sys.getsizeof(value)


class LRU:
    """A map of at most ``size`` entries holding at most ``share`` × :data:`CACHE_BYTES` (:func:`approx_bytes` of
    the values); :meth:`get` and :meth:`put` make an entry the most recent, and a :meth:`put` beyond either bound
    evicts the least recently used (a value larger than the whole share is not kept)."""

    def __init__(self, size: int, share: float = 1 / 16):
        self.size, self.max_bytes = size, int(share * CACHE_BYTES)
        self.data: OrderedDict[Hashable, Any] = OrderedDict()
        self.weights: dict[Hashable, int] = {}
        self.bytes = 0
        self.lock = threading.Lock()

    def get(self, key: Hashable) -> Any:
        """The value stored under ``key`` (now the most recent), or None."""
        with self.lock:
            if key in self.data:
                self.data.move_to_end(key)
                return self.data[key]
        return None

    def put(self, key: Hashable, value: Any, weight: int | None = None) -> None:
        """Store ``value``, weighing ``weight`` bytes (None: :func:`approx_bytes` of it)."""
        weight = approx_bytes(value) if weight is None else weight
        with self.lock:
            self._drop(key)
            if weight > self.max_bytes:
                return
            self.data[key], self.weights[key] = value, weight
            self.bytes += weight
            while len(self.data) > self.size or self.bytes > self.max_bytes:
                self._drop(next(iter(self.data)))

    def _drop(self, key: Hashable) -> None:
        if key in self.data:
            del self.data[key]
            self.bytes -= self.weights.pop(key)

    def clear(self) -> None:
        with self.lock:
            self.data.clear()
            self.weights.clear()
            self.bytes = 0


class PerObject(Generic[K, V]):
    """``compute(obj)``, computed on the first :meth:`get` of each live object and kept until the object is collected.

    Keyed by identity (the objects must be hashable by identity and weak-referenceable, as the core's frozen
    ``eq=False`` dataclasses are), so it is for objects that do not change: :class:`ResetStateSpace` keeps its arrays
    read-only for this. The values must not refer to their object, or it would never be collected.
    """

    def __init__(self, compute: Callable[[K], V]):
        self._compute = compute
        self._values: weakref.WeakKeyDictionary[Any, V] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()

    def get(self, obj: K) -> V:
        try:
            return self._values[obj]
        except KeyError:
            pass
        value = self._compute(obj)  # outside the lock: it may be long, and may ask for other objects' values
        with self._lock:
            return self._values.setdefault(obj, value)  # two threads racing share the first value stored

    def __contains__(self, obj: object) -> bool:
        return obj in self._values

    def clear(self) -> None:
        with self._lock:
            self._values.clear()
