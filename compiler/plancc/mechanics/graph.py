"""The transition graph G of chapter 3 (thesis §3.3, Figure 3.8) and
orientability (§7.3, Definition 3.6).
"""

from __future__ import annotations

import networkx as nx

from plancc.mechanics.transitions import Transition


def transition_graph(states, transitions: list[Transition]) -> nx.DiGraph:
    """Nodes: rest states. Arc u -> v for every tilt that may take u to v.

    Each arc carries `motions`: a list of dicts {direction, phi_lo, phi_hi,
    certain}, one per phi interval; `certain` is false when the friction rule
    allows more than one outcome for that interval (then the arc is only
    possible). `certain` on the arc is true if any of its motions is certain.
    """
    g = nx.DiGraph()
    g.add_nodes_from(states)
    for t in transitions:
        certain = len(t.to) == 1
        for v in t.to:
            if not g.has_edge(t.start, v):
                g.add_edge(t.start, v, motions=[], certain=False)
            data = g.edges[t.start, v]
            data["motions"].append({"direction": t.direction, "phi_lo": t.phi_lo,
                                    "phi_hi": t.phi_hi, "certain": certain,
                                    "frictionless": v == t.to_frictionless})
            data["certain"] = data["certain"] or certain
    return g


def frictionless_subgraph(g: nx.DiGraph) -> nx.DiGraph:
    """Arcs the frictionless model predicts (the thesis' G of chapter 3)."""
    keep = [(u, v) for u, v, d in g.edges(data=True)
            if any(m["frictionless"] for m in d["motions"])]
    return g.edge_subgraph(keep).copy() if keep else nx.DiGraph()


def certain_subgraph(g: nx.DiGraph) -> nx.DiGraph:
    """Arcs that stay certain under the friction rule."""
    keep = [(u, v) for u, v, d in g.edges(data=True) if d["certain"]]
    return g.edge_subgraph(keep).copy() if keep else nx.DiGraph()


def is_orientable(g: nx.DiGraph, states) -> bool:
    """Do the rest states form one strongly connected component (§7.3)?"""
    states = list(states)
    if len(states) <= 1:
        return True
    h = nx.DiGraph()
    h.add_nodes_from(states)
    h.add_edges_from((u, v) for u, v in g.edges() if u in h and v in h)
    return nx.is_strongly_connected(h)
