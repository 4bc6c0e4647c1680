"""A least-recently-used cache bounded by the bytes it holds, not only by its number of entries."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

__all__ = ["ByteLRU"]

V = TypeVar("V")


class ByteLRU(Generic[V]):
    """Keeps at most ``max_items`` values and ``max_bytes`` bytes (as told by ``size``); evicts the oldest first.

    A value larger than ``max_bytes`` on its own is returned but not kept. Thread-safe; a value is built
    outside the lock (two threads asking for the same new key may both build it; one is kept).
    """

    def __init__(self, max_bytes: int, max_items: int, size: Callable[[V], int]) -> None:
        self.max_bytes = int(max_bytes)
        self.max_items = int(max_items)
        self._size = size
        self._data: OrderedDict[Hashable, tuple[V, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    @property
    def nbytes(self) -> int:
        """Bytes held now."""
        return self._bytes

    def __len__(self) -> int:
        return len(self._data)

    def get(self, key: Hashable, build: Callable[[], V]) -> V:
        """The value for ``key``, built by ``build()`` (and kept if it fits) when absent."""
        with self._lock:
            hit = self._data.get(key)
            if hit is not None:
                self._data.move_to_end(key)
                return hit[0]
        value = build()
        nbytes = int(self._size(value))
        if nbytes > self.max_bytes:
            return value
        with self._lock:
            if key in self._data:
                return self._data[key][0]
            self._data[key] = (value, nbytes)
            self._bytes += nbytes
            while len(self._data) > self.max_items or self._bytes > self.max_bytes:
                _, (_, old) = self._data.popitem(last=False)
                self._bytes -= old
        return value

    def clear(self) -> None:
        """Forget every value."""
        with self._lock:
            self._data.clear()
            self._bytes = 0
