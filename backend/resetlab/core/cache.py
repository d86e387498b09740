"""The two caches of ResetLab: by content (:class:`LRU`) and by object (:class:`PerObject`).

- :class:`LRU` maps a hashable key (e.g. a system's :attr:`~resetlab.core.blocks.ResetStateSpace.content_key`) to a
  value, keeping the ``size`` most recently used: two equal systems compiled apart share what is stored under their
  content, and the oldest entries go first.
- :class:`PerObject` keeps a value derived from one live object (keyed by identity, :class:`weakref.WeakKeyDictionary`)
  and drops it with the object: what is derived from an immutable system is computed once per system.

Both are thread-safe: the API evaluates requests on worker threads.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

K = TypeVar("K")
V = TypeVar("V")


class LRU:
    """A map of at most ``size`` entries; :meth:`get` and :meth:`put` make an entry the most recent, and a
    :meth:`put` beyond ``size`` evicts the least recently used."""

    def __init__(self, size: int):
        self.size = size
        self.data: OrderedDict[Hashable, Any] = OrderedDict()
        self.lock = threading.Lock()

    def get(self, key: Hashable) -> Any:
        """The value stored under ``key`` (now the most recent), or None."""
        with self.lock:
            if key in self.data:
                self.data.move_to_end(key)
                return self.data[key]
        return None

    def put(self, key: Hashable, value: Any) -> None:
        with self.lock:
            self.data[key] = value
            self.data.move_to_end(key)
            while len(self.data) > self.size:
                self.data.popitem(last=False)

    def clear(self) -> None:
        with self.lock:
            self.data.clear()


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
