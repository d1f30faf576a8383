"""Griffe extension: the docstrings' Sphinx roles (``:func:`~pmp_schema.viz.animate```) as cross-references.

The docstrings keep the reST roles a reader of the source knows; on the site each becomes an mkdocstrings
cross-reference, so a reference to a name that does not exist fails a strict build.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj):`(~?)\.?([A-Za-z_][\w.]*)(\(\))?`")


def _reference(match: re.Match[str]) -> str:
    short, target = match.group(1), match.group(2)
    shown = target.rsplit(".", 1)[-1] if short else target
    return f"[`{shown}`][{target}]"


class SphinxRoles(griffe.Extension):
    """Rewrites ``:role:`target``` in every docstring into ``[`target`][target]``."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        """Rewrite one object's docstring as it is loaded."""
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(_reference, obj.docstring.value)
