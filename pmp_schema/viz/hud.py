"""A page's title and legend for a live meshcat view: panels drawn as images, fixed to the camera.

meshcat's server serves its own page, with no room for an overlay, and forwards only scene commands.
So the live viewer draws the title and the legend of :func:`~pmp_schema.viz.animate`'s pages as two
textured planes that are children of meshcat's camera: they stay at the view's top-left and
bottom-left corners however the view is turned, and they are drawn over the scene. They are laid out
for the 4:3 view the framing is fitted to (a wider window shows them a little in from the left edge).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from pmp_schema.viz.page_scene import LegendEntry

#: The camera's node in meshcat's scene tree; a child of it moves with the camera.
CAMERA = "/Cameras/default/rotated/<object>"
HUD = f"{CAMERA}/pmp_hud"
_FOV = np.radians(75.0)  # meshcat's default camera, vertical
_ASPECT = 4.0 / 3.0
_DEPTH = 0.5  # m in front of the camera, well past its near plane (0.01 m)
_VIEW_PX = 600  # the window height the panels' pixel sizes refer to
_SCALE = 2  # drawn at twice the size, for crisp text


class _Plane(mg.Geometry):
    """three.js's PlaneGeometry (meshcat 0.3.2 has no Python class for it): width x height (m), facing +z."""

    def __init__(self, width: float, height: float) -> None:
        super().__init__()
        self.width, self.height = float(width), float(height)

    def lower(self, object_data: Any) -> dict[str, Any]:
        """The geometry as three.js's JSON."""
        return {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width, "height": self.height}


def _font(size: int, *, bold: bool = False) -> ImageFont.FreeTypeFont:
    path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans", weight="bold" if bold else "normal"))
    return ImageFont.truetype(path, size * _SCALE)


def _rgb(color: Sequence[float]) -> tuple[int, int, int]:
    return tuple(int(round(255 * float(c))) for c in color[:3])  # type: ignore[return-value]


def _panel(rows: Sequence[tuple[str, ImageFont.FreeTypeFont, LegendEntry | None]]) -> Image.Image:
    """A rounded translucent white box with one line per row, a legend row led by its swatch."""
    pad_x, pad_y, gap, swatch = 10 * _SCALE, 6 * _SCALE, 3 * _SCALE, 24 * _SCALE
    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    sizes = [probe.textbbox((0, 0), text, font=font) for text, font, _ in rows]
    heights = [max(b[3] - b[1], font.size) for b, (_, font, _) in zip(sizes, rows, strict=True)]
    widths = [b[2] - b[0] + (swatch if entry else 0) for b, (_, _, entry) in zip(sizes, rows, strict=True)]
    w = max(widths) + 2 * pad_x
    h = sum(heights) + gap * (len(rows) - 1) + 2 * pad_y
    image = Image.new("RGBA", (w, h), (0, 0, 0, 0))
    draw = ImageDraw.Draw(image)
    draw.rounded_rectangle((0, 0, w - 1, h - 1), radius=4 * _SCALE, fill=(255, 255, 255, 219))
    y = pad_y
    for (text, font, entry), height in zip(rows, heights, strict=True):
        x = pad_x
        if entry is not None:
            _swatch(draw, entry, x, y + height // 2)
            x += swatch
        draw.text((x, y), text, font=font, fill=(17, 17, 17, 255))
        y += height + gap
    return image


def _swatch(draw: ImageDraw.ImageDraw, entry: LegendEntry, x: int, mid: int) -> None:
    """The page legend's swatch: a box (solid, or faint and dashed for a ghost), a line, or a dot."""
    s, color = _SCALE, _rgb(entry.color)
    if entry.style == "line":
        draw.line((x, mid, x + 18 * s, mid), fill=(*color, 255), width=2 * s)
    elif entry.style == "dot":
        draw.ellipse((x, mid - 6 * s, x + 11 * s, mid + 5 * s), fill=(*color, 255), outline=(68, 68, 68, 255), width=s)
    else:
        alpha = 102 if entry.style == "ghost" else 255
        draw.rectangle((x, mid - 6 * s, x + 18 * s, mid + 5 * s), fill=(*color, alpha),
                       outline=(68, 68, 68, alpha), width=s)


def title_image(title: str) -> Image.Image:
    """The page's title box (17 px bold, as the page's heading)."""
    return _panel([(title, _font(17, bold=True), None)])


def legend_image(legend: Sequence[LegendEntry]) -> Image.Image:
    """The page's legend box: a swatch and a label (12 px) per entry."""
    font = _font(12)
    return _panel([(e.label, font, e) for e in legend])


def _place(vis: meshcat.Visualizer, name: str, image: Image.Image, *, corner: str) -> None:
    """Show ``image`` at a corner ("top-left" or "bottom-left") of the view, 10 px in from its edges."""
    half_h = _DEPTH * np.tan(_FOV / 2)
    metre_per_px = 2 * half_h / (_VIEW_PX * _SCALE)
    w, h = image.size[0] * metre_per_px, image.size[1] * metre_per_px
    inset = 10 * _SCALE * metre_per_px
    x = -half_h * _ASPECT + inset + w / 2
    y = half_h - inset - h / 2 if corner == "top-left" else -half_h + inset + h / 2
    png = io.BytesIO()
    image.save(png, format="PNG")
    texture = mg.ImageTexture(image=mg.PngImage(png.getvalue()))
    # Transparent, not depth-tested: three.js draws it after the scene's opaque objects, over them.
    material = mg.MeshBasicMaterial(map=texture, transparent=True, depthTest=False, depthWrite=False)
    node = vis[HUD][name]
    node.set_object(mg.Mesh(_Plane(w, h), material))
    pose = np.eye(4)
    pose[:3, 3] = (x, y, -_DEPTH)
    node.set_transform(pose)


def show(vis: meshcat.Visualizer, *, title: str, legend: Sequence[LegendEntry]) -> None:
    """Fix the title (top-left) and the legend (bottom-left) to the view of a live meshcat server."""
    clear(vis)
    _place(vis, "title", title_image(title), corner="top-left")
    if legend:
        _place(vis, "legend", legend_image(legend), corner="bottom-left")


def clear(vis: meshcat.Visualizer) -> None:
    """Remove the panels."""
    vis[HUD].delete()
