"""Secrets out of storage URLs and out of the error text that echoes them.

A storage can carry a credential in several forms: the password of
``scheme://USER:PASS@HOST`` (also with an unescaped ``@``, ``/`` or ``:``
in PASS), a query parameter (``?password=...``, ``sslpassword``, a token
or key), or a libpq keyword string (``host=H password=PASS``). `redact`
replaces each of them by ``***`` in a URL shown to the user (stdout,
stderr, logs, provenance); `scrub` removes every piece of the URL's secrets
from other text, such as a driver's error message that echoes the URL in
its own way (libpq splits ``PASS`` at an unescaped ``@`` and names the
rest as the host). A ``passfile`` is a path, not a secret, and stays.
"""
from __future__ import annotations

import re
from urllib.parse import unquote

__all__ = ["MASK", "redact", "scrub", "secrets_of"]

#: What a secret is replaced with.
MASK = "***"
_KEY = r"(?:[\w.-]*(?:pass(?!file\b)|pwd|secret|token|key|auth|credential)[\w.-]*)"
# ?KEY=VALUE / &KEY=VALUE / ;KEY=VALUE in a URL: the value ends at & or # (or ; or space)
_QUERY = re.compile(rf"(?i)([?&;]\s*{_KEY}\s*=)([^&#;\s]*)")
# KEY=VALUE in a libpq keyword string: VALUE is 'quoted' (\' and \\ escapes) or runs to the next space
_KEYWORD = re.compile(rf"(?i)(\b{_KEY}\s*=\s*)('(?:[^'\\]|\\.)*'?|\S*)")
#: Pieces shorter than this are not searched for in other text (they would mask unrelated letters).
_SHORTEST = 3
_PIECES = re.compile(r"[@:/?#&=;\s'\"]+")


def _userinfo(url: str) -> tuple[str, str, str] | None:
    """(scheme, userinfo, the rest after its last @) of a scheme://USERINFO@REST URL, else None."""
    if "://" not in url:
        return None
    scheme, rest = url.split("://", 1)
    if "@" not in rest:
        return None
    cred, host = rest.rsplit("@", 1)  # the last @: an unescaped @ in the password stays in cred
    return scheme, cred, host


def redact(url: str) -> str:
    """`url` with every credential replaced by *** (module docstring)."""
    if "://" not in url:
        return _KEYWORD.sub(lambda m: m.group(1) + MASK, url)
    parts = _userinfo(url)
    if parts is not None:
        scheme, cred, host = parts
        if ":" in cred:
            cred = cred.split(":", 1)[0] + ":" + MASK
        url = f"{scheme}://{cred}@{host}"
    return _QUERY.sub(lambda m: m.group(1) + MASK, url)


def secrets_of(url: str) -> list[str]:
    """The secrets in `url` (module docstring) as given and percent-decoded,
    with their pieces between URL delimiters, longest first."""
    found = []
    parts = _userinfo(url)
    if parts is not None and ":" in parts[1]:
        found.append(parts[1].split(":", 1)[1])
    pattern = _QUERY if "://" in url else _KEYWORD
    found += [m.group(2) for m in pattern.finditer(url)]
    pieces: set[str] = set()
    for secret in found:
        for form in (secret, unquote(secret), secret.strip("'")):
            pieces.update(p for p in [form, *_PIECES.split(form)] if len(p) >= _SHORTEST)
    return sorted(pieces, key=len, reverse=True)


def scrub(text: str, url: str) -> str:
    """`text` (e.g. a driver's error message) with every piece of `url`'s secrets replaced by ***."""
    for piece in secrets_of(url):
        text = text.replace(piece, MASK)
    text = _QUERY.sub(lambda m: m.group(1) + MASK, text)
    return _KEYWORD.sub(lambda m: m.group(1) + MASK, text)
