"""What each `pichs` command does, and the command line itself (cli.py): the only layer that
parses arguments, prints, or writes reports. plan.py (plan and demo), evalsim.py, generate.py,
bench.py and bench_report.py, hardware.py (the LCM loop), standin.py (simulated robots and motion
capture on the bus), replay.py.
"""
