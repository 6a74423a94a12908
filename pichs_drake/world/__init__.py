"""The Drake world of a scene, with one set of ports whatever is behind them: the simulated
station (station.py: MultibodyPlant, SceneGraph, the robots' drive; its small systems in
systems.py) and the LCM back end for hardware (lcm_station.py, lcm_io.py: poses in, commands out,
e-stop and status). Controllers cannot tell which they drive.
"""
