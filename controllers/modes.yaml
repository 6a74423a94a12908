# Pushing-mode parameters (pichs_drake.modes.solve.ModeConfig). Defaults from the authors' configuration.
# Load with pichs_drake.config.load_config(ModeConfig, path).
residual_weights: [1.0, 1.0, 1.5]   # [-] fx, fy, tau weights of the L1 residual in J_F
direction_weight: 10.0              # [-] beta of the desired twist in J_MF
neighbour_weight_2_robots: 0.0      # [-] 2 robots: the desired direction only
neighbour_weight_3_plus: 1.0        # [-] 3+ robots: 1 for each neighbour
neighbour_count: 5                  # [-]
neighbour_angle_deg: 20.0           # [deg]
spacing_m: 0.1                      # [m] contact candidates along the boundary
max_candidates: 100                 # [-]
solver_candidates: 16               # [-] candidates given to the exact selection
standoff_m: 0.03                    # [m] robot pre-contact gap
push_speed_mps: 0.3                 # [m/s]
intent_rotation_radps: 0.25         # [rad/s]
keep_best: 3                        # [-] (twist, mode) pairs kept per obstacle and gap
