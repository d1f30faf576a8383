"""The HTML of a self-contained meshcat page: the viewer, its commands, and an overlay of title, legend and clock.

The page's script inflates the recorded commands (deflate, base64), hands them to ``MeshCat.Viewer``,
copies meshes for ghosts (each mesh is stored once), opens meshcat's animation controls, and each frame
updates the time readout and the labels of objects. ``#t=1.5`` in the URL pauses the animation at 1.5 s
of the page's clock; ``#t=end`` at its end; ``&hide=robot,scene`` hides those top-level nodes (to
measure, in a screenshot, where they were). An optional inset is a second viewer of the same scene with
its own camera, kept at the main viewer's time, the bodies in it translucent.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence

from pmp_schema.viz.page_scene import LegendEntry

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; font-family: Helvetica, Arial, sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
.pmp-box {{ position: absolute; background: rgba(255, 255, 255, 0.86); color: #111; border-radius: 4px;
  padding: 6px 10px; font-size: 13px; pointer-events: none; }}
#pmp-title {{ left: 10px; top: 10px; max-width: 55vw; }}
#pmp-title h1 {{ font-size: 17px; margin: 0 0 3px 0; }}
#pmp-time {{ font-family: monospace; font-size: 13px; }}
#pmp-legend {{ left: 10px; bottom: 10px; max-width: 45vw; font-size: 12px; }}
#pmp-legend div {{ margin: 1px 0; white-space: nowrap; }}
.pmp-swatch {{ display: inline-block; width: 18px; height: 11px; margin-right: 6px; vertical-align: middle;
  border: 1px solid #444; }}
.pmp-swatch.line {{ height: 0; border-width: 2px 0 0 0; border-radius: 0; }}
.pmp-swatch.dot {{ width: 11px; border-radius: 50%; }}
.pmp-swatch.ghost {{ opacity: 0.4; border-style: dashed; }}
.pmp-label {{ position: absolute; font-size: 12px; padding: 1px 4px; background: rgba(255,255,255,0.8);
  border-radius: 3px; pointer-events: none; transform: translate(8px, -50%); white-space: nowrap; }}
#pmp-inset {{ right: 10px; bottom: 10px; width: 32vw; height: 24vw; padding: 0; overflow: hidden;
  border: 2px solid #333; }}
#pmp-inset-pane {{ width: 100%; height: 100%; }}
#pmp-inset-caption {{ position: absolute; left: 0; top: 0; background: rgba(255,255,255,0.86); padding: 2px 6px;
  font-size: 12px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="pmp-labels"></div>
<div id="pmp-title" class="pmp-box"><h1>{title}</h1><div id="pmp-time">t = 0.00 s</div></div>
<div id="pmp-legend" class="pmp-box">{legend}</div>
{inset}
<script>
{bundle}
</script>
<script>
var pmp = {data};
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{script}
</script>
</body>
</html>
"""

INSET = """<div id="pmp-inset" class="pmp-box"><div id="pmp-inset-pane"></div>
<div id="pmp-inset-caption">{caption}</div></div>"""

SCRIPT = """
function pmpPath(p) { return p.split("/").filter(Boolean); }
async function pmpCommands() {
  const raw = Uint8Array.from(atob(pmp.commands), c => c.charCodeAt(0));
  const inflated = new Blob([raw]).stream().pipeThrough(new DecompressionStream("deflate"));
  const bytes = new Uint8Array(await new Response(inflated).arrayBuffer());
  const out = [];
  let o = 0;
  for (const n of pmp.sizes) { out.push(bytes.slice(o, o + n)); o += n; }
  return out;
}
function pmpLoad(v, cmds) {
  cmds.slice(0, pmp.n_scene).forEach(c => v.handle_command_bytearray(c));
  for (const [src, dst, opacity] of pmp.clones) {
    const s = v.scene_tree.find(pmpPath(src).concat(["<object>"])).object;
    const c = s.clone();
    c.material = s.material.clone();
    c.material.opacity = opacity; c.material.transparent = true; c.material.depthWrite = false;
    v.set_object(pmpPath(dst), c);
  }
  cmds.slice(pmp.n_scene).forEach(c => v.handle_command_bytearray(c));
}
function pmpTime(v) {
  const a = v.animator;
  return a.actions.length ? Math.min(a.actions[0].time, a.duration) : 0;
}
function pmpProject(v, path) {
  const e = v.scene_tree.find(pmpPath(path)).object.matrixWorld.elements;
  const cam = v.camera;
  cam.updateMatrixWorld();
  const w = cam.matrixWorldInverse.elements, p = cam.projectionMatrix.elements;
  const x = [e[12], e[13], e[14], 1];
  const mul = (m, u) => [0, 1, 2, 3].map(r => m[r] * u[0] + m[4 + r] * u[1] + m[8 + r] * u[2] + m[12 + r] * u[3]);
  const c = mul(p, mul(w, x));
  if (c[3] <= 0) return null;
  const el = v.dom_element;
  return [(c[0] / c[3] + 1) / 2 * el.clientWidth, (1 - c[1] / c[3]) / 2 * el.clientHeight];
}
function pmpFrame(inset) {
  const t = pmpTime(viewer);
  document.getElementById("pmp-time").textContent =
    "t = " + t.toFixed(2) + " s of " + pmp.duration.toFixed(2) + " s";
  const box = document.getElementById("pmp-labels");
  box.innerHTML = "";
  for (const [path, text] of pmp.labels) {
    const xy = pmpProject(viewer, path);
    if (!xy) continue;
    const d = document.createElement("div");
    d.className = "pmp-label"; d.textContent = text;
    d.style.left = xy[0] + "px"; d.style.top = xy[1] + "px";
    box.appendChild(d);
  }
  if (inset) { inset.animator.seek(t); inset.set_dirty(); }
  requestAnimationFrame(() => pmpFrame(inset));
}
(async function () {
  const cmds = await pmpCommands();
  pmpLoad(viewer, cmds);
  viewer.gui.open();
  if (viewer.gui.__folders["Scene"]) viewer.gui.__folders["Scene"].close();
  let inset = null;
  if (pmp.inset) {
    const pane = document.getElementById("pmp-inset-pane");
    inset = new MeshCat.Viewer(pane);
    // meshcat sizes a view to the window's height; the inset's is its own box's.
    const resize = inset.set_3d_pane_size.bind(inset);
    inset.set_3d_pane_size = () => resize(pane.offsetWidth, pane.offsetHeight);
    inset.set_3d_pane_size();
    pmpLoad(inset, cmds);
    inset.gui.domElement.style.display = "none";
    inset.animator.pause();
    inset.set_property(["Cameras", "default", "rotated", "<object>"], "position", pmp.inset.position);
    inset.controls.target.set(...pmp.inset.target);
    // The bodies turn translucent in the inset, so that the hand does not hide what it holds.
    for (const path of pmp.inset.fade) {
      inset.scene_tree.find(pmpPath(path)).object.traverse(o => {
        if (o.material) { o.material = o.material.clone(); o.material.transparent = true;
          o.material.opacity = Math.min(o.material.opacity, 0.25); o.material.depthWrite = false; }
      });
    }
    inset.controls.update();
  }
  const where = window.location.hash + window.location.search;
  const m = /[#&?]t=([0-9.]+|end)/.exec(where);
  if (m && viewer.animator.actions.length > 0) {
    const a = viewer.animator;
    const t = m[1] === "end" ? a.duration : parseFloat(m[1]);
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }
  // After the seek: the animation keys some nodes' visibility.
  const hide = /[#&?]hide=([A-Za-z0-9_,]+)/.exec(where);
  if (hide) for (const name of hide[1].split(",")) viewer.scene_tree.find(["meshcat", name]).object.visible = false;
  pmpFrame(inset);
  window.pmpReady = true;
  document.title = document.title + " [ready]";
})();
"""


def legend_html(entries: Sequence[LegendEntry]) -> str:
    """The legend's rows: a swatch in the entry's colour and style, then its label."""
    rows = []
    for e in entries:
        r, g, b = (int(round(255 * c)) for c in e.color)
        style = f"background: rgb({r},{g},{b});" if e.style != "line" else f"border-color: rgb({r},{g},{b});"
        rows.append(f'<div><span class="pmp-swatch {e.style}" style="{style}"></span>{html.escape(e.label)}</div>')
    return "\n".join(rows)


def page(*, title: str, bundle: str, legend: Sequence[LegendEntry], data: dict, inset_caption: str | None) -> str:
    """The whole page.

    Args:
        title: shown as the page's title and heading.
        bundle: meshcat's viewer script.
        legend: the legend's entries.
        data: the script's data (commands, sizes, clones, labels, inset camera, duration); JSON-able.
        inset_caption: the inset's caption, or ``None`` for no inset.

    """
    inset = INSET.format(caption=html.escape(inset_caption)) if inset_caption is not None else ""
    return PAGE.format(title=html.escape(title), legend=legend_html(legend), inset=inset, bundle=bundle,
                       data=json.dumps(data).replace("</", "<\\/"), script=SCRIPT)
