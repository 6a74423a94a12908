"""Running a plan closed-loop: the supervisor as a Drake system (supervisor.py: the plan and its
progress in the Context, replanning from observed poses, the vehicle's drive) and the runner
that builds the execution diagram around a back end and advances it (runner.py).
"""
