"""EvalSim: a short Drake rollout of one candidate push and its verdict (rollout.py), the rules
it shares with the execution (rules.py: settings, stop rules, verdict), the first candidates of a
scene (candidates.py) and rollouts in parallel processes (pool.py).
"""
from pichs_drake.evalsim.rollout import EvalResult, EvalSim
from pichs_drake.evalsim.rules import EvalSimConfig

__all__ = ["EvalResult", "EvalSim", "EvalSimConfig"]
