"""Registry: a named set of interchangeable model functions (name -> function).

Owns the mapping from a scene key's allowed names to the functions that implement them; must not
hold any model itself (the entries live in :mod:`jaxmps.models` and the component modules).
:data:`jaxmps.scene.SCHEMA` takes a registry as a key's ``choices``, so a name registered here is
accepted by the scene validation, listed in ``jaxmps show --keys`` and built by the step: adding a
model variant is one function, one ``@REGISTRY.register("name")`` line and its test.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["Registry"]


class Registry:
    """An ordered name -> function map for the scene key ``key``.

    Iterating yields the names (in registration order, then ``extra``: allowed names that
    select no function, such as ``'none'``); ``name in registry`` tests membership;
    ``registry[name]`` returns the function or raises a ``KeyError`` naming the key, the name and
    what is registered.
    """

    def __init__(self, key: str, doc: str = "", extra: tuple[str, ...] = ()) -> None:
        self.key = key
        self.doc = doc
        self.extra = tuple(extra)  # allowed names with no function (e.g. 'none')
        self._entries: dict[str, Callable[..., Any]] = {}

    def register(self, name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """Decorator: register ``fn`` under ``name`` (a name may be registered once)."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.key}: a registry name must be a non-empty string, "
                             f"got {name!r}")

        def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
            if name in self._entries:
                raise ValueError(f"{self.key}: {name!r} is already registered")
            self._entries[name] = fn
            return fn

        return deco

    def unregister(self, name: str) -> None:
        """Remove ``name`` (tests that register a toy entry clean up with this)."""
        del self._entries[name]

    def __getitem__(self, name: str) -> Callable[..., Any]:
        try:
            return self._entries[name]
        except KeyError:
            allowed = ", ".join(repr(n) for n in self._entries)
            raise KeyError(f"{self.key}: {name!r} is not registered; allowed: {allowed}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries or name in self.extra

    def __iter__(self) -> Iterator[str]:
        return iter([*self._entries, *self.extra])

    def __len__(self) -> int:
        return len(self._entries) + len(self.extra)

    def __repr__(self) -> str:
        return f"Registry({self.key!r}: {', '.join(self._entries)})"
