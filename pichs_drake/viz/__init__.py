"""Pictures, read only: matplotlib figures of scenes, clearance graphs, modes and plans
(scene_plot.py, wccg_plot.py, modes_plot.py, plan_plot.py) and Meshcat recordings and pose
displays (meshcat_viz.py, pose_display.py). Nothing here changes what it draws.
"""
