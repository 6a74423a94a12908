# Robot transit to pre-contact poses (pichs_drake.modes.transit.TransitConfig).
cell_m: 0.05          # [m] planning grid
margin_m: 0.02        # [m] clearance added to the robot radius (below the 3 cm pre-contact standoff)
speed_mps: 0.5        # [m/s] transit speed (authors' configuration)
check_step_m: 0.01    # [m] spacing of exact checks along shortcuts
