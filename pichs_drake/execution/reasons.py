"""How an execution that is not a success says why: the beginnings of the reasons the
SupervisorSystem gives with status `execution_failed` (and of the replan causes it records).
Plain strings without imports, so that a report (`apps/bench.py`, which must not load Drake to
start) classifies a run by the same words the supervisor wrote."""
from __future__ import annotations

CORRIDOR_CLOSED = "the corridor is still closed"  # the replans ran out: "... after N replans (last: CAUSE)"
REPLAN_FAILED = "replan: "  # a replan found no plan: "replan: STATUS (REASON)"
VEHICLE_TOUCHED = "the vehicle touched "  # "... an obstacle (NAME)" | "... a robot (NAME)"
VEHICLE_NOT_ARRIVED = "the vehicle did not reach its goal"
VEHICLE_BLOCKED = "the vehicle stopped: "  # an obstacle moved into its way and no corridor leads on from there
PARKING = "parking: "  # an idle robot cannot get (or did not get) clear of the vehicle's corridor
TRANSIT = "transit: "  # a push's transit failed (a replan cause: "after NAME: transit: ...")
