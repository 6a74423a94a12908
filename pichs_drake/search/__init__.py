"""Planning over validated pushes: PICHS (pichs.py: selective expansion, look-ahead, presearch),
what a plan is and what a search may spend (plan.py), the kinematic look-ahead (lookahead.py),
the cost-to-go map (cost_to_go.py), pushing an obstacle out of a region (push_out.py) and the
paper's baselines (baselines.py). The search talks to the physics only through EvalSim.
"""
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.search.plan import Budget, PushTask, SearchResult

__all__ = ["Budget", "Pichs", "PushTask", "SearchConfig", "SearchResult"]
