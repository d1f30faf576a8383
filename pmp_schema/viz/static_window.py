"""A meshcat window that keeps the scene in memory and writes it as one HTML page, with no server.

``meshcat.Visualizer()`` normally starts a ZMQ/websocket server process whose only part needed for a
static page is its scene tree and ``get_scene`` answer. This window plays that part in-process, so a
page is written without sockets, subprocesses or anything to shut down.
"""

from __future__ import annotations

import base64
import importlib.resources
from dataclasses import dataclass, field
from typing import Any

import umsgpack

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{bundle}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var pmpCommands = [{commands}];
{seek_hook}
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""

# Commands run in order; once all are in, "#t=1.5" in the URL pauses the animation at 1.5 s (screenshots,
# links to a moment) and "#t=end" at its end. Without it the animation plays as meshcat does.
_SEEK_HOOK = """
(async function () {
  for (const data of pmpCommands) {
    const res = await fetch("data:application/octet-binary;base64," + data);
    viewer.handle_command_bytearray(new Uint8Array(await res.arrayBuffer()));
  }
  const m = /[#&?]t=([0-9.]+|end)/.exec(window.location.hash + window.location.search);
  if (m && viewer.animator.actions.length > 0) {
    const a = viewer.animator;
    const t = m[1] === "end" ? a.duration : parseFloat(m[1]);
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }
  window.pmpReady = true;
  document.title = document.title + " [ready]";
})();
"""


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

    def _commands(self) -> list[bytes]:
        out: list[bytes] = []
        stack = [self._root]
        animations: list[bytes] = []
        while stack:
            node = stack.pop(0)
            out.extend(b for b in (node.object, *node.properties, node.transform) if b is not None)
            if node.animation is not None:
                animations.append(node.animation)
            stack.extend(node.children.values())
        # The animation binds to objects by path, so it must come after every object exists.
        return out + animations

    def get_scene(self) -> str:
        """The whole scene as one self-contained HTML page (the meshcat bundle inlined)."""
        bundle = importlib.resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text("utf-8")
        commands = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in self._commands())
        title = self.title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
        return _PAGE.format(title=title, bundle=bundle, commands=commands, seek_hook=_SEEK_HOOK)

    def close(self) -> None:
        """Nothing to close: no server was started."""

    def __repr__(self) -> str:
        return f"StaticWindow({self.title!r})"
