# markdown_blocks.py - generated blocks inside hand-written Markdown pages
"""Generated text between two markers in a Markdown page; the rest of the page is left as written.

A page holds any number of blocks, each named by a key::

    <!-- BEGIN GENERATED interface: run `auvdock docs` to update -->
    ...generated text...
    <!-- END GENERATED interface -->

:func:`page_with_block` gives the page as it should read (the block's body
replaced, everything outside it kept), so a generator and a test compare the
same text: :func:`stale_pages` lists the pages that differ, :func:`write_pages`
writes them.
"""
from collections.abc import Mapping
from pathlib import Path
from typing import Optional

__all__ = ["UPDATE_COMMAND", "begin_marker", "end_marker", "replace_block", "page_with_block",
           "stale_pages", "write_pages"]

UPDATE_COMMAND = "auvdock docs"


def begin_marker(key: str) -> str:
    """The line that opens the generated block ``key``."""
    return f"<!-- BEGIN GENERATED {key}: run `{UPDATE_COMMAND}` to update -->"


def end_marker(key: str) -> str:
    """The line that closes the generated block ``key``."""
    return f"<!-- END GENERATED {key} -->"


def replace_block(text: str, key: str, body: str) -> str:
    """``text`` with the lines between the markers of ``key`` replaced by ``body``.

    Raises
    ------
    ValueError
        The markers are missing, repeated or out of order.
    """
    begin, end = begin_marker(key), end_marker(key)
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise ValueError(f"expected one {begin!r} line followed by one {end!r} line")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{body.strip(chr(10))}\n{end}{tail}"


def page_with_block(path: Path, key: str, body: str, title: Optional[str] = None,
                    text: Optional[str] = None) -> str:
    """The page at ``path`` (or ``text``, a page already amended) with block ``key`` set to ``body``.

    A page that does not exist yet is started with ``# title`` and the block alone.
    """
    if text is None:
        path = Path(path)
        if not path.exists():
            return (f"# {title or path.stem}\n\n{begin_marker(key)}\n{body.strip(chr(10))}\n"
                    f"{end_marker(key)}\n")
        text = path.read_text()
    try:
        return replace_block(text, key, body)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def stale_pages(pages: Mapping[Path, str]) -> list:
    """The pages whose file is missing or differs from the text given for it."""
    return [p for p, text in pages.items() if not Path(p).exists() or Path(p).read_text() != text]


def write_pages(pages: Mapping[Path, str]) -> list:
    """Write the pages that are stale; returns their paths."""
    stale = stale_pages(pages)
    for p in stale:
        Path(p).parent.mkdir(parents=True, exist_ok=True)
        Path(p).write_text(pages[p])
    return stale
