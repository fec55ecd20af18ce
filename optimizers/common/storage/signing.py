"""Signed checkpoints: a checkpoint is a pickle (an optimiser's whole live state), so it is
read back only if this user's own key signed it. A plain trainer's checkpoint
(:mod:`.plain_state`) is signed the same way, though reading it runs no code: the signature
still says whose run it is.

The key is 32 random bytes in ``$XDG_CONFIG_HOME/humanoid-crawl/checkpoint.key`` (default
``~/.config/humanoid-crawl/checkpoint.key``, or ``$HUMANOID_CRAWL_KEY_FILE``), created on first
use with mode 0600, outside every run folder. A checkpoint file is ``MAGIC``, the HMAC-SHA256
of the pickle under that key, then the pickle. One that is unsigned, signed with another key
or changed after signing is refused before anything is unpickled; ``--trust-checkpoint``
(``trust=True``) reads it anyway, for a checkpoint of your own from another machine.

Why a signature and not a pickle-free format: an optimiser's state is whatever its plugin
keeps (pycma's whole strategy object, SB3's model and optimiser, generators), and only pickle
captures all of it for an exact resume; the signature keeps that exactness and still runs no
code from a file someone else wrote.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import tempfile
from pathlib import Path

MAGIC = b"HCCKPT1\n"
DIGEST = hashlib.sha256().digest_size


def key_path() -> Path:
    """Where this user's checkpoint key lives."""
    explicit = os.environ.get("HUMANOID_CRAWL_KEY_FILE")
    if explicit:
        return Path(explicit)
    config = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return config / "humanoid-crawl" / "checkpoint.key"


KEY_BYTES = 32


def _read_key(path: Path) -> bytes:
    key = path.read_bytes()
    if len(key) != KEY_BYTES:
        raise ValueError(f"the checkpoint key {path} is not {KEY_BYTES} bytes; remove it (a new one is made, and "
                         f"checkpoints signed with the old one are refused)")
    return key


def _key() -> bytes:
    path = key_path()
    try:
        return _read_key(path)
    except FileNotFoundError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True)
    # written whole to a temporary file, then linked into place: no process ever reads half a key,
    # and of two processes starting at once the first link wins and both use its key
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".checkpoint-key.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(secrets.token_bytes(KEY_BYTES))
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o600)
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
    finally:
        os.unlink(tmp)
    return _read_key(path)


def check_key() -> None:
    """Make the key if there is none; ``ValueError`` if the one there is broken."""
    _key()


def sign(data: bytes) -> bytes:
    """``data`` with its signature in front, as a checkpoint file holds it."""
    return MAGIC + hmac.new(_key(), data, hashlib.sha256).digest() + data


class UntrustedFile(ValueError):
    """A signed file whose signature is missing, foreign or broken."""


PICKLE_RISK = "a checkpoint is a pickle, and unpickling runs code"
PLAIN_RISK = "it is plain data, but of a run this key did not make"


def verify(blob: bytes, what: str, trust: bool = False, restart: str = "restart the run",
           risk: str = PICKLE_RISK) -> bytes:
    """The data of a signed ``blob``, or :class:`UntrustedFile` naming ``what``, the ``risk`` of
    loading it anyway and the way out (deleting it does ``restart``)."""
    if blob.startswith(MAGIC) and len(blob) >= len(MAGIC) + DIGEST:
        signature, data = blob[len(MAGIC):len(MAGIC) + DIGEST], blob[len(MAGIC) + DIGEST:]
        if trust or hmac.compare_digest(signature, hmac.new(_key(), data, hashlib.sha256).digest()):
            return data
        reason = "is signed with another key or was changed after it was written"
    else:
        if trust:
            return blob
        reason = "is not signed"
    raise UntrustedFile(f"{what} {reason}, so it is not loaded ({risk}); delete it to {restart}, or pass "
                        f"--trust-checkpoint if you made it yourself")
