"""API keys and their scopes, and who a request comes from (no FastAPI here).

Only SHA-256 digests of the keys are kept; every configured digest is compared
(``hmac.compare_digest``) whatever matches, and a key is known afterwards by a short
fingerprint of its digest (:func:`key_id`), never by itself.
"""

from __future__ import annotations

import hashlib
import hmac
from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

__all__ = ["ANONYMOUS", "Caller", "KeyRing", "KeyScope", "bearer_token", "key_id"]

#: The owner recorded for what a caller without a key stores.
ANONYMOUS = "anonymous"


class KeyScope(IntEnum):
    """What a key may do; a higher scope includes the lower ones."""

    READ = 1
    WRITE = 2
    ADMIN = 3


def _digest(token: str) -> bytes:
    return hashlib.sha256(token.encode("utf-8")).digest()


def key_id(token: str) -> str:
    """The public name of a key: 16 hex digits of a hash of its digest."""
    return "key-" + hashlib.sha256(_digest(token)).hexdigest()[:16]


def bearer_token(request_headers: Iterable[tuple[bytes, bytes]]) -> str | None:
    """The token of an ``Authorization: Bearer`` header (``None`` without one)."""
    for name, value in request_headers:
        if name == b"authorization":
            scheme, _, token = value.decode("latin-1").partition(" ")
            if scheme.lower() == "bearer" and token.strip():
                return token.strip()
            return ""  # present but not a bearer token: never a valid key
    return None


@dataclass(frozen=True, slots=True)
class Caller:
    """Who sent a request: the key's id and scope (``None``: no key), and the address."""

    key_id: str | None
    scope: KeyScope | None
    address: str

    @property
    def owner(self) -> str:
        """What a map stored by this caller records as its owner."""
        return self.key_id or ANONYMOUS

    @property
    def is_admin(self) -> bool:
        return self.scope is KeyScope.ADMIN


class KeyRing:
    """The configured keys, by digest."""

    def __init__(self, entries: dict[bytes, KeyScope] | None = None) -> None:
        self._entries = dict(entries or {})

    @classmethod
    def parse(cls, text: str, *, where: str = "GRIDPILOT_API_KEYS") -> KeyRing:
        """Keys from ``KEY:scope`` entries separated by commas or new lines."""
        entries: dict[bytes, KeyScope] = {}
        for number, line in enumerate(text.splitlines(), 1):
            for item in line.split("#", 1)[0].split(","):
                item = item.strip()
                if not item:
                    continue
                token, sep, scope = item.rpartition(":")
                if not sep or not token.strip():
                    raise ValueError(f"{where} line {number}: an entry is not KEY:scope")
                try:
                    entries[_digest(token.strip())] = KeyScope[scope.strip().upper()]
                except KeyError:
                    raise ValueError(
                        f"{where} line {number}: scope {scope.strip()!r} is not "
                        "read, write or admin"
                    ) from None
        return cls(entries)

    @classmethod
    def load(cls, keys: str, keys_file: Path | None) -> KeyRing:
        """The keys of the settings: the variable's and the file's together."""
        ring = cls.parse(keys)
        if keys_file is not None:
            from_file = cls.parse(keys_file.read_text(encoding="utf-8"), where=str(keys_file))
            ring._entries.update(from_file._entries)
        return ring

    @property
    def enabled(self) -> bool:
        return bool(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def scope_of(self, token: str) -> KeyScope | None:
        """The token's scope, or ``None``; the time taken does not depend on which key
        matched or how much of it."""
        digest = _digest(token)
        found: KeyScope | None = None
        for known, scope in self._entries.items():
            if hmac.compare_digest(known, digest):
                found = scope
        return found
