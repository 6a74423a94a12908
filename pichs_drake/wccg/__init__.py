"""The W-clearance connectivity graph: is there a W-clear corridor from the vehicle's start to its
goal, and if not, which reachable bottleneck gaps block it (graph.py); the corridor polyline
(corridor.py); a networkx view for drawing and inspection (nx_view.py). Geometry only: no physics.
"""
from pichs_drake.wccg.graph import WCCG, Bridge, FrontierGap, QueryResult

__all__ = ["WCCG", "Bridge", "FrontierGap", "QueryResult"]
