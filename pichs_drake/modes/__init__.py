"""Gap-conditioned pushing modes: the quasi-static friction model of a pushed obstacle
(mechanics.py), contact candidates (contacts.py), motion intents beside a gap (intents.py), the
mode optimisation on Drake's MathematicalProgram (solve.py), the ModeTable (table.py), modes in
world terms for people (report.py) and robot transit to pre-contact poses (transit.py). Nothing
here simulates.
"""
from pichs_drake.modes.intents import Intent, best_modes_for_gap, intents_for_gap
from pichs_drake.modes.solve import Mode, ModeConfig, solve_mode
from pichs_drake.modes.table import ModeTable

__all__ = ["Intent", "Mode", "ModeConfig", "ModeTable", "best_modes_for_gap", "intents_for_gap", "solve_mode"]
