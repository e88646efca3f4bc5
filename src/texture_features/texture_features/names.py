"""Checking a user's pick from a fixed set of names (descriptor blocks, sliding fingers)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from texture_features.errors import TextureFeaturesError


def known_subset(
    names: Iterable[str],
    known: Sequence[str],
    what: str,
    error: type[TextureFeaturesError],
    context: str = "",
) -> tuple[str, ...]:
    """``names`` in ``known``'s order, each at most once; ``error`` names the ones that are not.

    ``what`` is the kind of name in the message ("finger", "descriptor block"), ``context``
    where the list came from (prefixed to the message).
    """
    picked = tuple(names)
    prefix = f"{context}: " if context else ""
    unknown = [n for n in picked if n not in known]
    if unknown:
        raise error(
            f"{prefix}unknown {what}(s) {', '.join(map(repr, unknown))}; "
            f"known {what}s: {', '.join(known)}"
        )
    repeated = sorted({n for n in picked if picked.count(n) > 1}, key=known.index)
    if repeated:
        raise error(f"{prefix}{what}(s) listed twice: {', '.join(map(repr, repeated))}")
    return tuple(n for n in known if n in picked)
