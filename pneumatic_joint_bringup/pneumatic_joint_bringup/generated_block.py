"""A block of a Markdown file that a command renders: the text between two marker lines."""

from __future__ import annotations


def replace_block(text: str, begin: str, end: str, block: str, where: str) -> str:
    """``text`` with the block from marker ``begin`` to marker ``end`` replaced by ``block``.

    ``block`` includes the markers; ``where`` names the text in the error.

    Raises:
        ValueError: the text lacks the markers (or has them out of order).
    """
    first, last = text.find(begin), text.find(end)
    if first < 0 or last < first:
        raise ValueError(f"{where} has no block {begin!r} ... {end!r}")
    return text[:first] + block + text[last + len(end):]
