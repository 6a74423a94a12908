"""Figures of a PICHS run: ranked frontier gaps (paper Fig. 3) and a snapshot strip with WCCG
overlays after each push (Fig. 4: the start's reachable face growing toward the goal)."""
from __future__ import annotations

from pathlib import Path

from pichs_drake.viz.scene_plot import new_figure, save_figure
from pichs_drake.viz.wccg_plot import draw_wccg
from pichs_drake.wccg.graph import WCCG


def save_ranked_gaps_png(scene, ranked, path: str | Path) -> Path:
    """The start state's WCCG with its frontier gaps numbered by PICHS rank, C + C_pre beside."""
    w = WCCG(scene)
    q = w.query(corridor=False)
    X, Y = scene.workspace.size
    fig, ax = new_figure((min(13.0, 1.3 * X + 2.0), min(10.0, 1.2 * Y + 1.5)))
    draw_wccg(ax, w, q)
    for k, (g, c, p) in enumerate(ranked):
        (x0, y0), (x1, y1) = g.bridge.points
        ax.annotate(f"#{k + 1}: C={c:.1f} s + Cpre={p:.1f} s", (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                    xytext=(6, -14), textcoords="offset points", fontsize=8, color="#5a1a8a", zorder=9,
                    bbox=dict(fc="white", ec="#5a1a8a", alpha=0.85, boxstyle="round,pad=0.2"))
    ax.set_title(f"{scene.name}: frontier gaps ranked by Cost(g) = C(g | L, SR) + C_pre(g)", fontsize=10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return save_figure(fig, path)


def save_snapshot_strip_png(states, titles, path: str | Path) -> Path:
    """One panel per state (start, after each push), each with its WCCG overlay."""
    n = len(states)
    X, Y = states[0].workspace.size
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = new_figure((cols * (0.75 * X + 1.5), rows * (0.75 * Y + 1.6)), rows, cols, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, s, t in zip(axes.ravel(), states, titles):
        w = WCCG(s)
        draw_wccg(ax, w, w.query(corridor=True))
        ax.set_title(t, fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    return save_figure(fig, path)


def draw_search_tree(ax, result) -> None:
    """The search tree from `SearchResult.trace`: states as nodes (depth down), every rollout an
    edge to its child (green) or a dead end (red x); the plan's path drawn thick."""
    import networkx as nx

    G = nx.DiGraph()
    G.add_node(0, depth=0)
    fails: dict[int, int] = {}
    for t in result.trace:
        if t["child"] is not None:
            G.add_node(t["child"], depth=t["depth"] + 1)
            G.add_edge(t["node"], t["child"], label=f"{t['obstacle']} {t['intent']}")
        elif t["simulated"]:
            fails[t["node"]] = fails.get(t["node"], 0) + 1
    by_depth: dict[int, list[int]] = {}
    for n, d in G.nodes(data="depth"):
        by_depth.setdefault(d, []).append(n)
    pos = {n: (i - 0.5 * (len(ns) - 1), -d) for d, ns in by_depth.items() for i, n in enumerate(sorted(ns))}
    plan_nodes = [0]
    for task in result.plan:  # follow the children whose push is the plan's next task
        nxt = [v for v in G.successors(plan_nodes[-1]) if G.edges[plan_nodes[-1], v]["label"].startswith(task.obstacle)]
        if not nxt:
            break
        plan_nodes.append(nxt[0])
    nx.draw_networkx_edges(G, pos, ax=ax, edge_color="#2ca02c", arrows=True)
    nx.draw_networkx_edges(G, pos, ax=ax, edgelist=list(zip(plan_nodes, plan_nodes[1:])), width=4,
                           edge_color="#1f77b4")
    nx.draw_networkx_nodes(G, pos, ax=ax, node_size=260, node_color="#dddddd", edgecolors="k")
    nx.draw_networkx_labels(G, pos, ax=ax, font_size=7)
    nx.draw_networkx_edge_labels(G, pos, ax=ax, edge_labels=nx.get_edge_attributes(G, "label"), font_size=6)
    for n, k in fails.items():
        if n in pos:
            ax.annotate(f"{k} failed", pos[n], xytext=(10, -12), textcoords="offset points", fontsize=7,
                        color="#d62728")
    ax.set_title(f"search tree: {result.expansions} expansions, {result.sim_calls} simulations, "
                 f"plan of {result.pushes} push(es) (thick)", fontsize=9)
    ax.axis("off")
