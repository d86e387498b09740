"""The two caches: LRU by key (eviction order, refresh on use, threads) and PerObject by identity (once per object,
dropped with it, shared under a race)."""

import gc
import threading
import weakref

import numpy as np

from resetlab.core.cache import CACHE_BYTES, LRU, PerObject, approx_bytes


def test_lru_evicts_the_least_recently_used():
    c = LRU(2)
    c.put("a", 1)
    c.put("b", 2)
    c.put("c", 3)  # over size: "a", the oldest, goes
    assert c.get("a") is None and c.get("b") == 2 and c.get("c") == 3
    assert list(c.data) == ["b", "c"]


def test_lru_get_and_put_make_an_entry_the_most_recent():
    c = LRU(2)
    c.put("a", 1)
    c.put("b", 2)
    assert c.get("a") == 1  # "a" is now the most recent: "b" is the oldest
    c.put("c", 3)
    assert c.get("b") is None and c.get("a") == 1 and c.get("c") == 3
    c.put("a", 10)  # a new value for a present key, made the most recent
    c.put("d", 4)
    assert list(c.data) == ["a", "d"] and c.get("a") == 10 and c.get("c") is None


def test_lru_miss_and_clear():
    c = LRU(3)
    assert c.get("missing") is None
    c.put(("tuple", b"bytes"), [1])
    assert c.get(("tuple", b"bytes")) == [1]
    c.clear()
    assert c.get(("tuple", b"bytes")) is None and len(c.data) == 0


def test_lru_under_concurrent_writers_keeps_its_size():
    c = LRU(50)

    def writer(k):
        for i in range(2000):
            c.put((k, i), i)
            c.get((k, i // 2))

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(c.data) == 50


class _Thing:
    """Hashable by identity and weak-referenceable, as the core's eq=False dataclasses."""


def test_per_object_computes_once_per_object():
    calls: list[_Thing] = []

    def compute(obj: _Thing) -> int:
        calls.append(obj)
        return len(calls)

    memo = PerObject(compute)
    a, b = _Thing(), _Thing()
    assert memo.get(a) == 1 and memo.get(a) == 1  # computed on the first get only
    assert memo.get(b) == 2  # another object: its own value
    assert calls == [a, b] and a in memo and b in memo
    memo.clear()
    assert a not in memo and memo.get(a) == 3


def test_per_object_drops_the_value_with_the_object():
    memo: PerObject[_Thing, list[int]] = PerObject(lambda obj: [1, 2, 3])
    a = _Thing()
    value = memo.get(a)
    ref = weakref.ref(a)
    del a
    gc.collect()
    assert ref() is None and len(memo._values) == 0
    assert value == [1, 2, 3]  # the value itself lives on where it is still referenced


def test_per_object_race_shares_the_first_value_stored():
    both_computing = threading.Barrier(2)
    memo: PerObject[_Thing, object] = PerObject(lambda obj: (both_computing.wait(), object())[1])  # both at once
    got: list[object] = []
    a = _Thing()
    threads = [threading.Thread(target=lambda: got.append(memo.get(a))) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(got) == 2 and got[0] is got[1] is memo.get(a)


def test_lru_is_bounded_by_bytes_too():
    c = LRU(100, share=2000 / CACHE_BYTES)  # 2000 bytes
    one = approx_bytes(np.zeros(100))  # 800 bytes of data and the array's header
    assert 800 < one < 1000
    for k in range(5):
        c.put(k, np.zeros(100))
    assert list(c.data) == [3, 4] and c.bytes == 2 * one  # the oldest went first, within 2000 bytes
    c.put(4, np.zeros(10))  # replacing a value re-weighs it
    assert c.bytes == one + approx_bytes(np.zeros(10))
    c.put("big", np.zeros(1000))  # larger than the whole share: not kept, nothing evicted for it
    assert c.get("big") is None and list(c.data) == [3, 4]
    c.clear()
    assert c.bytes == 0 and not c.data


def test_approx_bytes_counts_parts_once():
    a = np.zeros(1000)
    assert approx_bytes([a, a]) < approx_bytes([a, np.zeros(1000)])  # a shared array counted once
    assert approx_bytes({"x": a, "y": b"z" * 1000}) > 9000


def test_weighing_a_value_whose_dicts_another_thread_fills():
    # a compiled controller shares systems whose caches other requests fill while the cache weighs it
    import threading
    import time

    from resetlab.core.cache import approx_bytes

    shared: dict[int, float] = {i: float(i) for i in range(2000)}
    value = {"system": [shared, {"inner": shared}]}
    stop = threading.Event()

    def fill() -> None:  # a cache that grows
        k = 10_000
        while not stop.is_set():
            shared[k] = 1.0
            k += 1
            time.sleep(0)

    t = threading.Thread(target=fill)
    t.start()
    try:
        for _ in range(50):
            assert approx_bytes(value) > 2000 * 24
    finally:
        stop.set()
        t.join()
