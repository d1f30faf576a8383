"""Small-world figures of the learnt concept graph: clustering, characteristic path length and sigma.

The graph has one node per neuron of every map and hub, an edge for every learnt connection (hub
bindings, and each growing map's own topology of neighbouring neurons). Sigma compares it with random
graphs of the same number of nodes and edges (the same mean degree): sigma = (C / C_rand) / (L / L_rand),
and a small world has sigma > 1 (clustered like a lattice, short paths like a random graph).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

if TYPE_CHECKING:
    from pmp_schema.concepts.network import ConceptNetwork


@dataclass(frozen=True)
class SmallWorld:
    """Small-world figures of a graph.

    Attributes:
        nodes: number of neurons in the graph's largest connected component.
        edges: number of connections in it.
        clustering: average clustering coefficient C.
        path_length: characteristic (mean shortest) path length L, in hops.
        random_clustering: C of random graphs of the same size and mean degree.
        random_path_length: L of those random graphs.
        sigma: (C / C_rand) / (L / L_rand).

    """

    nodes: int
    edges: int
    clustering: float
    path_length: float
    random_clustering: float
    random_path_length: float
    sigma: float


def concept_graph(cn: ConceptNetwork) -> nx.Graph:
    """Build the learnt graph of a concept network, nodes named (layer, neuron index)."""
    g = nx.Graph()
    for name, som in cn.maps.items():
        g.add_nodes_from((name, i) for i in range(som.size))
        g.add_edges_from(((name, a), (name, b)) for a, b in som.edges)
    for hub in (cn.provincial, cn.connector):
        for k, members in hub.members.items():
            g.add_edges_from(((hub.name, k), (s, i)) for s, i in members)
    return g


def _largest(g: nx.Graph) -> nx.Graph:
    if g.number_of_nodes() == 0:
        return g
    return g.subgraph(max(nx.connected_components(g), key=len)).copy()


def measure(g: nx.Graph, *, seed: int = 0, references: int = 5) -> SmallWorld:
    """Small-world figures of a graph against ``references`` random G(n, m) graphs."""
    core = _largest(g)
    n, m = core.number_of_nodes(), core.number_of_edges()
    if n < 3 or m < 2:
        return SmallWorld(n, m, 0.0, float("nan"), 0.0, float("nan"), float("nan"))
    c = nx.average_clustering(core)
    length = nx.average_shortest_path_length(core)
    rc, rl = [], []
    for r in range(references):
        ref = _largest(nx.gnm_random_graph(n, m, seed=seed + r))
        rc.append(nx.average_clustering(ref))
        rl.append(nx.average_shortest_path_length(ref))
    c_r, l_r = float(np.mean(rc)), float(np.mean(rl))
    sigma = (c / c_r) / (length / l_r) if c_r > 0 else float("inf")
    return SmallWorld(n, m, float(c), float(length), c_r, l_r, float(sigma))


def small_world(cn: ConceptNetwork, *, references: int = 5) -> SmallWorld:
    """Small-world figures of a concept network's learnt graph."""
    return measure(concept_graph(cn), seed=cn.seed, references=references)
