"""A meshcat window that keeps the scene in memory and writes it as one HTML page, with no server.

``meshcat.Visualizer()`` normally starts a ZMQ/websocket server process whose only part needed for a
static page is its scene tree and ``get_scene`` answer. This window plays that part in-process, so a
page is written without sockets, subprocesses or anything to shut down. Its commands are stored once
each, deflated; a ghost's meshes are copies made in the browser (:meth:`StaticWindow.clone`).
"""

from __future__ import annotations

import base64
import importlib.resources
import json
import re
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import umsgpack

from pmp_schema.errors import InvalidParameterError
from pmp_schema.viz.page_scene import LegendEntry
from pmp_schema.viz.page_template import page


@dataclass
class _Node:
    object: bytes | None = None
    transform: bytes | None = None
    properties: list[bytes] = field(default_factory=list)
    animation: bytes | None = None
    children: dict[str, _Node] = field(default_factory=dict)


class StaticWindow:
    """Stands in for ``meshcat.visualizer.ViewerWindow``: records commands, answers ``get_scene``.

    Args:
        title: the page's title.

    """

    def __init__(self, title: str = "MeshCat") -> None:
        self.title = title
        self._root = _Node()
        self._clones: list[tuple[str, str, float]] = []
        #: Legend entries shown on the page.
        self.legend: list[LegendEntry] = []
        #: (meshcat path of a node, text) labels drawn next to the nodes.
        self.labels: list[tuple[str, str]] = []
        #: The page's clock at the animation's end (s).
        self.duration = 0.0
        #: An inset's camera {"position", "target"} in the camera's frame, and caption; or None.
        self.inset: dict[str, Sequence[float]] | None = None
        self.inset_caption = ""

    def clone(self, source: str, target: str, opacity: float) -> None:
        """Draw at ``target`` a copy of the object at ``source`` (its geometry shared), at ``opacity``."""
        self._clones.append((source, target, float(opacity)))

    def _node(self, path: str) -> _Node:
        node = self._root
        for part in filter(None, path.split("/")):
            node = node.children.setdefault(part, _Node())
        return node

    def send(self, command: Any) -> None:
        """Apply one meshcat command to the scene tree, as the meshcat server would."""
        data = command.lower()
        kind, path = data["type"], data["path"]
        packed = umsgpack.packb(data)
        if kind == "delete":
            parts = [p for p in path.split("/") if p]
            if not parts:
                self._root = _Node()
            else:
                self._node("/".join(parts[:-1])).children.pop(parts[-1], None)
            return
        node = self._node(path)
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def _commands(self) -> tuple[list[bytes], int]:
        out: list[bytes] = []
        stack = [self._root]
        animations: list[bytes] = []
        while stack:
            node = stack.pop(0)
            out.extend(b for b in (node.object, *node.properties, node.transform) if b is not None)
            if node.animation is not None:
                animations.append(node.animation)
            stack.extend(node.children.values())
        # The animation binds to objects by path, so it must come after every object (and clone) exists.
        return out + animations, len(out)

    def get_scene(self) -> str:
        """The whole scene as one self-contained HTML page (the meshcat bundle inlined)."""
        bundle = importlib.resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text("utf-8")
        commands, n_scene = self._commands()
        data = {"commands": base64.b64encode(zlib.compress(b"".join(commands), 9)).decode("ascii"),
                "sizes": [len(c) for c in commands], "n_scene": n_scene, "clones": self._clones,
                "labels": self.labels, "inset": self.inset, "duration": self.duration}
        return page(title=self.title, bundle=bundle, legend=self.legend, data=data,
                    inset_caption=self.inset_caption if self.inset is not None else None)

    def close(self) -> None:
        """Nothing to close: no server was started."""

    def __repr__(self) -> str:
        return f"StaticWindow({self.title!r})"


def read_commands(html: str) -> list[dict]:
    """The meshcat commands a page written by :meth:`StaticWindow.get_scene` holds, in order (for checking pages)."""
    found = re.search(r"^var pmp = (\{.*\});$", html, re.M)
    if found is None:
        raise InvalidParameterError("not a page written by pmp_schema.viz: no scene data")
    data = json.loads(found.group(1).replace("<\\/", "</"))
    raw = zlib.decompress(base64.b64decode(data["commands"]))
    out, offset = [], 0
    for n in data["sizes"]:
        out.append(umsgpack.unpackb(raw[offset:offset + n]))
        offset += n
    return out
