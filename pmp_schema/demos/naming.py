"""The naming games of the paper (Figs. 2-4): teach five objects, then probe the concept small world."""

from __future__ import annotations

from pathlib import Path

from pmp_schema.concepts import ConceptNetwork, Percept, State, size_from_extents
from pmp_schema.viz import concept_figures

FIVE = {
    "yellow cylinder": Percept(color=(1, 1, 0), shape="cylinder", size=size_from_extents((0.06, 0.06, 0.12))),
    "red pyramid": Percept(color=(1, 0, 0), shape="pyramid", size=size_from_extents((0.08, 0.08, 0.07))),
    "blue container": Percept(color=(0, 0, 1), shape="container", size=size_from_extents((0.2, 0.15, 0.1))),
    "green cube": Percept(color=(0, 1, 0), shape="cube", size=size_from_extents((0.05, 0.05, 0.05))),
    "white sphere": Percept(color=(1, 1, 1), shape="sphere", size=size_from_extents((0.035, 0.035, 0.035))),
}


def _sal(s: State) -> str:
    return ", ".join(f"{m} {v:.2f}" for m, v in s.saliency.items())


def _loop(s: State) -> str:
    """What the saliency loop did: the b the relaxation started with, the b asked for, what is attended."""
    mode = f"exploring, attends to {', '.join(s.attention)}" if s.exploring else "simulating"
    return f"b {s.b_used:.2f} -> {s.b:.2f}, {mode}"


def run(out_dir: Path, *, seed: int = 0) -> list[str]:
    """Run every naming-game case, write its figures into ``out_dir`` and say what happened.

    Args:
        out_dir: directory for the figures (created if missing).
        seed: seed of the concept network.

    Returns:
        human-readable lines, one or more per case.

    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cn = ConceptNetwork(seed=seed)
    lines: list[str] = []
    written: list[Path] = []

    def plot_map_activity(state: State, path: Path, *, title: str) -> None:
        written.append(concept_figures.plot_map_activity(state, path, title=title))

    def plot_retroactivation(state: State, path: Path, *, title: str) -> None:
        written.append(concept_figures.plot_retroactivation(state, path, title=title))
    for words, p in FIVE.items():
        t = cn.teach(p, words)
        s = cn.perceive(p, words, learn=False)
        plot_map_activity(s, out / f"teach_{words.replace(' ', '_')}.png", title=f"teaching: {words}")
        lines.append(f"taught {words!r}: neurons {t.neurons}, words {t.words}, grew {', '.join(t.grew)}")
    lines.append(f"network: {cn.neurons}")

    s = cn.perceive(Percept(color=(1, 0, 0)), learn=False)
    plot_map_activity(s, out / "partial_cue_red.png", title="partial cue: red colour alone")
    lines.append(f"partial cue red -> words {cn.recall_words(s)}, shape winner {s.winners['shape']}")

    s = cn.imagine("yellow cylinder")
    plot_map_activity(s, out / "words_yellow_cylinder.png", title="words alone: yellow cylinder")
    lines.append(f"words 'yellow cylinder' -> colour {s.winners['color']}, shape {s.winners['shape']}")

    top = cn.imagine("blue cube")
    plot_map_activity(top, out / "imagine_blue_cube.png", title="imagined: blue cube")
    plot_retroactivation(
        top, out / "retroactivation_blue_cube.png", title="retro-activation from 'blue cube'"
    )
    real = cn.perceive(Percept(color=(0, 0, 1), shape="cube", size=FIVE["green cube"].size), learn=False)
    v = cn.compare(top, real)
    lines.append(
        f"'blue cube' vs a real blue cube: resonant={v.resonant}, global saliency {v.global_saliency:.2f}"
    )

    goal = cn.imagine("red container")
    plot_retroactivation(goal, out / "retroactivation_red_container.png", title="goal: red container")
    for colour, rgb in (("green", (0, 1, 0)), ("red", (1, 0, 0))):
        seen = Percept(color=rgb, shape="container", size=FIVE["blue container"].size)
        s = cn.perceive(seen, learn=False)
        plot_map_activity(
            s, out / f"goal_red_container_vs_{colour}.png", title=f"{colour} container, bottom up"
        )
        v = cn.compare(goal, s)
        mism = ", ".join(v.mismatched)
        verdict = "goal present" if v.resonant else f"goal not present (mismatch in {mism})"
        lines.append(f"goal 'red container', {colour} container in view: {verdict}")

    sphere = Percept(color=(0, 1, 0), shape="sphere", size=FIVE["white sphere"].size)
    s = cn.perceive(sphere, "green container", learn=False)
    plot_map_activity(
        s, out / "contradiction_green_sphere.png", title=f"green sphere called 'green container': {_loop(s)}"
    )
    plot_retroactivation(
        s, out / "contradiction_green_sphere_in_time.png", title=f"green sphere called 'green container': {_loop(s)}"
    )
    lines.append(f"green sphere + 'green container': saliency {_sal(s)}; {_loop(s)}")

    novel = Percept(color=(0.5, 0.2, 0.8), shape="torus", size=size_from_extents((0.4, 0.4, 0.05)))
    before = cn.neurons
    s = cn.perceive(novel, "purple torus")
    plot_map_activity(s, out / "novel_object.png", title=f"novel object, purple torus: {_loop(s)}")
    lines.append(f"novel object: saliency {_sal(s)}; {_loop(s)}; grew {before} -> {cn.neurons}")
    cn.teach(novel, "purple torus")
    s = cn.perceive(novel, "purple torus", learn=False)
    lines.append(f"after teaching it: global saliency {s.global_saliency:.2f} (threshold {cn.threshold})")

    stick = ConceptNetwork(seed=seed)
    cube_p = Percept(color=(0, 1, 0), shape="cuboid", size=FIVE["green cube"].size)
    stick_p = Percept(color=(0, 1, 0), shape="cuboid", size=size_from_extents((0.3, 0.02, 0.02)))
    stick.teach(cube_p, "green cube")
    stick.teach(stick_p, "green stick")
    a, b = stick.perceive(cube_p, learn=False), stick.perceive(stick_p, learn=False)
    v = stick.compare(a, b)
    lines.append(
        f"green cube vs green stick: mismatch in {', '.join(v.mismatched)}; "
        f"named {stick.recall_words(a)} and {stick.recall_words(b)}"
    )

    sw = cn.small_world()
    lines.append(
        f"small world: clustering {sw.clustering:.3f} (random {sw.random_clustering:.3f}), path length "
        f"{sw.path_length:.2f} (random {sw.random_path_length:.2f}), sigma {sw.sigma:.2f}"
    )
    return lines + [f"  wrote {p}" for p in written]
