# Robot transit to pre-contact poses (pichs_drake.modes.transit.TransitConfig), and the transit
# follower that drives the robots (and the vehicle) along their paths.
cell_m: 0.05                 # [m] planning grid
margin_m: 0.02               # [m] clearance added to the robot radius (below the 3 cm pre-contact standoff)
speed_mps: 0.5               # [m/s] transit speed (authors' configuration)
check_step_m: 0.01           # [m] spacing of exact checks along shortcuts
follow_gain_per_s: 3.0       # [1/s] the follower's proportional correction toward its path
follow_max_speed_mps: 0.6    # [m/s] the follower's command cap (at least speed_mps and the vehicle's speed: room to catch up)
