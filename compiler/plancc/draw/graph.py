"""`plancc draw graph`: the transition graph of the analysis, like the
thesis' Figure 3.8 (docs/pictures.md).

Nodes are the rest states (left-palm states in the left column, right-palm
states in the right one, in edge order: a deterministic layout); an arc
u -> v for every tilt that may take u to v (plancc.mechanics.graph.transition_graph),
labelled with its direction and phi intervals in degrees. A solid arc is
certain for some of its intervals (the friction rule gives one outcome); a
dashed arc is only possible (an arrival that may roll on, or an outcome the
friction rule adds); an interval marked '*' is one the friction rule adds
(not the frictionless outcome).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from plancc.mechanics.analysis import Analysis
from plancc.draw.common import new_figure
from plancc.model.states import LEFT

LEFT_COLOR = "#c6dbef"
RIGHT_COLOR = "#fdd0a2"


class GraphEdge(NamedTuple):
    start: object          # State
    end: object            # State
    label: str             # one line per phi interval: "cw 53.7-141.7°"
    certain: bool
    intervals: tuple       # ((direction, phi_lo, phi_hi, certain, frictionless), ...) in rad


class GraphData(NamedTuple):
    nodes: tuple           # rest states, in drawing order
    labels: dict           # state -> "a:left"
    pos: dict              # state -> (x, y)
    edges: tuple           # GraphEdge, sorted by (start, end)


def interval_text(direction: str, lo: float, hi: float, frictionless: bool = True) -> str:
    return f"{direction} {math.degrees(lo):.1f}–{math.degrees(hi):.1f}°" + ("" if frictionless else "*")


def graph_data(a: Analysis) -> GraphData:
    """Nodes, deterministic positions and labelled arcs of the transition graph."""
    names = a.geometry.edge_names
    g = a.graph
    nodes = tuple(sorted(g.nodes, key=lambda s: (s.palm != LEFT, s.edge)))
    pos = {}
    for palm_is_left in (True, False):
        col = [s for s in nodes if (s.palm == LEFT) == palm_is_left]
        for i, s in enumerate(col):
            y = 0.0 if len(col) == 1 else 1.0 - 2.0 * i / (len(col) - 1)
            pos[s] = (-1.0 if palm_is_left else 1.0, y)
    edges = []
    for u, v in sorted(g.edges):
        d = g.edges[u, v]
        ms = sorted(d["motions"], key=lambda m: (m["direction"], m["phi_lo"]))
        ivs = tuple((m["direction"], m["phi_lo"], m["phi_hi"], m["certain"], m["frictionless"]) for m in ms)
        label = "\n".join(interval_text(m[0], m[1], m[2], m[4]) for m in ivs)
        edges.append(GraphEdge(u, v, label, bool(d["certain"]), ivs))
    return GraphData(nodes, {s: s.label(names) for s in nodes}, pos, tuple(edges))


def graph_figure(a: Analysis, title: str = ""):
    """The figure of `plancc draw graph`."""
    import networkx as nx
    from matplotlib.lines import Line2D

    data = graph_data(a)
    n_side = max(1, max(sum(1 for s in data.nodes if s.palm == LEFT),
                        sum(1 for s in data.nodes if s.palm != LEFT)))
    fig = new_figure(9.0, max(4.5, 1.3 * n_side + 1.5))
    ax = fig.add_subplot(1, 1, 1)
    g = nx.DiGraph()
    g.add_nodes_from(data.nodes)
    g.add_edges_from((e.start, e.end) for e in data.edges)
    colors = [LEFT_COLOR if s.palm == LEFT else RIGHT_COLOR for s in data.nodes]
    nx.draw_networkx_nodes(g, data.pos, nodelist=list(data.nodes), node_color=colors, node_size=1500,
                           edgecolors="#333333", linewidths=1.0, ax=ax)
    nx.draw_networkx_labels(g, data.pos, labels=data.labels, font_size=10, ax=ax)
    rad = 0.12
    for e in data.edges:
        # an arc with a partner the other way bows a little; one between two
        # states of the same palm (none in the example parts) bows clear of the column
        curve = 0.5 if e.start.palm == e.end.palm else rad if g.has_edge(e.end, e.start) else 0.0
        style = "solid" if e.certain else "dashed"
        color = "#1f77b4" if e.start.palm == LEFT else "#d95f02"
        nx.draw_networkx_edges(g, data.pos, edgelist=[(e.start, e.end)], ax=ax, style=style,
                               edge_color=color, width=1.3, arrows=True, arrowsize=14,
                               node_size=1500, connectionstyle=f"arc3,rad={curve}")
        # put the label on the arc, staggered along it so labels of arcs that
        # leave the same node do not sit on top of each other
        (x0, y0), (x1, y1) = data.pos[e.start], data.pos[e.end]
        t = 0.27  # near the start node: cw labels left of the middle, ccw ones right of it
        mx, my = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
        if curve:  # the arc bows to the right of its direction
            dx, dy = x1 - x0, y1 - y0
            bow = 2 * curve * t * (1 - t)  # the quadratic Bezier of arc3
            mx, my = mx + bow * dy, my - bow * dx
        ax.text(mx, my, e.label, fontsize=6.5, color=color, ha="center", va="center", zorder=5,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": color, "lw": 0.4, "alpha": 0.9})
    ax.set_xlim(-1.45, 1.45)
    ax.set_ylim(-1.25, 1.25)
    ax.axis("off")
    ax.text(-1.0, 1.2, "left palm", ha="center", fontsize=10, fontweight="bold")
    ax.text(1.0, 1.2, "right palm", ha="center", fontsize=10, fontweight="bold")
    ax.legend(handles=[Line2D([], [], color="#1f77b4", label="tilt cw (from the left palm)"),
                       Line2D([], [], color="#d95f02", label="tilt ccw (from the right palm)"),
                       Line2D([], [], color="#555555", ls="--", label="only possible (friction rule)")],
              loc="lower center", ncol=3, fontsize=7, frameon=False, bbox_to_anchor=(0.5, -0.06))
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
