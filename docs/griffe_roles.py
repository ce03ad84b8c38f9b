"""A griffe extension for the API reference: Sphinx roles in docstrings as Markdown.

The docstrings of sharewalk are numpy-style with reStructuredText inline markup:
``:class:`~sharewalk.models.WalkerGeometry```, ``:func:`validate```, a paragraph ending in
``::`` before an indented example. Markdown has no roles, so they are rewritten as code
spans (``WalkerGeometry``, the last component for ``~`` names, as Sphinx shows them), and
``::`` becomes ``:``; the indented block stays a code block.

A paragraph of prose after the items of a ``Parameters`` (or ``Attributes``...) section is
text to numpydoc readers, but griffe's numpy parser reads it as one more item (and warns
on its lines): such a paragraph is moved under a ``Notes`` heading. Only the rendered
text changes; the sources are left as they are.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: ``:role:`target``` or ``:role:`~target``` (or with an explicit title: ``:role:`title <target>```).
ROLE = re.compile(r":(?:py:)?(?:class|func|meth|attr|data|mod|obj|exc|const|ref|term):`(~?)([^`<]*?)\s*(?:<([^`>]+)>)?`")


def _role(match: re.Match[str]) -> str:
    tilde, text, target = match.groups()
    if target:  # :role:`title <target>`
        return f"`{text.strip()}`"
    return f"`{text.rsplit('.', 1)[-1] if tilde else text}`"


#: Numpy sections whose body is a list of ``name : type`` items.
ITEM_SECTIONS = ("Parameters", "Other Parameters", "Attributes", "Raises", "Warns", "Receives")
SECTION = re.compile(r"^([A-Z][A-Za-z]*(?: [A-Za-z]+)?)\n-{3,}$")
ITEM = re.compile(r"^\*{0,2}[A-Za-z_][\w.]*(\s*,\s*\*{0,2}[A-Za-z_][\w.]*)*(\s+:.*|\s*:\s*)?$")


def prose_after_items(text: str) -> str:
    """``text`` with each prose paragraph that follows the items of an item section moved
    under a ``Notes`` heading (the item sections of numpydoc hold nothing else)."""
    lines = text.split("\n")
    out: list[str] = []
    in_items = False
    for i, line in enumerate(lines):
        header = i + 1 < len(lines) and SECTION.match(line + "\n" + lines[i + 1])
        if header:
            in_items = line in ITEM_SECTIONS
        elif (in_items and line and not line[0].isspace() and not re.match(r"^-{3,}$", line)
              and (i == 0 or not lines[i - 1].strip()) and not ITEM.match(line)):
            out += ["Notes", "-----"]
            in_items = False
        out.append(line)
    return "\n".join(out)


def rst_to_markdown(text: str) -> str:
    """The docstring ``text`` with its Sphinx roles as code spans and ``::`` as ``:``."""
    text = ROLE.sub(_role, text)
    return re.sub(r"(\S)::(\n\s*\n)", r"\1:\2", text)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring griffe loads (:func:`rst_to_markdown`)."""

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rst_to_markdown(prose_after_items(obj.docstring.value))
