"""The networkx view of a WCCG: centroid nodes for components, bridge nodes for local passages,
centroid-bridge edges, and bridge-bridge edges between passages that share a component and bound
the same free face. Built on demand; the queries themselves run on arrays (graph.py)."""
from __future__ import annotations

import networkx as nx
import numpy as np

from pichs_drake.wccg.graph import WCCG


def build_graph(w: WCCG) -> nx.Graph:
    """networkx Graph of the WCCG `w` (node keys: ('c', component), ('b', k))."""
    G = nx.Graph(width=w.width)
    comps = w.components()
    for comp in comps:
        if comp[0] == -1:
            members = [w.names[i] for i in comp[1:]]
            G.add_node(("c", "wall"), kind="centroid", name="wall", members=members, movable=False,
                       xy=tuple(map(float, 0.5 * w.size)))
        else:
            name = "+".join(w.names[i] for i in comp)
            G.add_node(("c", name), kind="centroid", name=name, members=[w.names[i] for i in comp],
                       movable=bool(all(w.movable[i] for i in comp)),
                       xy=tuple(map(float, w.centroids[comp].mean(0))))
    bridges = w.bridges()
    sides = [w.bridge_probes(br) for br in bridges]
    faces = w.face_ids(np.vstack(sides)).reshape(-1, 2) if bridges else np.zeros((0, 2), int)
    by_comp: dict[str, list[int]] = {}
    for k, (br, f) in enumerate(zip(bridges, faces)):
        fa = tuple(int(x) for x in f)
        G.add_node(("b", k), kind="bridge", between=br.between, obstacles=br.obstacles, width=br.width,
                   points=br.points, movable=br.movable, blocked=br.width < w.width, faces=fa,
                   xy=tuple(map(float, np.mean(br.points, axis=0))))
        for c in br.between:
            G.add_edge(("c", c), ("b", k), kind="centroid-bridge")
            by_comp.setdefault(c, []).append(k)
    for c, ks in by_comp.items():
        for i, k1 in enumerate(ks):
            for k2 in ks[i + 1:]:
                shared = {f for f in G.nodes[("b", k1)]["faces"] if f >= 0} & \
                         {f for f in G.nodes[("b", k2)]["faces"] if f >= 0}
                if shared:
                    G.add_edge(("b", k1), ("b", k2), kind="bridge-bridge", via=c, faces=tuple(sorted(shared)))
    return G
