# Pushing-mode parameters (pichs_drake.modes.solve.ModeConfig). Defaults from the authors' configuration.
residual_weights: [1.0, 1.0, 1.5]   # [-] fx, fy, tau weights of the L1 residual in J_F
direction_weight: 10.0              # [-] beta of the desired twist in J_MF
neighbour_weight_2_robots: 0.0      # [-] 2 robots: the desired direction only
neighbour_weight_3_plus: 1.0        # [-] 3+ robots: 1 for each neighbour
neighbour_count: 5                  # [-] neighbouring twists in J_MF
neighbour_angle_deg: 20.0           # [deg] how far the neighbours turn the desired direction
spacing_m: 0.1                      # [m] contact candidates along the boundary
max_candidates: 100                 # [-] on one obstacle
solver_candidates: 16               # [-] candidates given to the exact selection
standoff_m: 0.03                    # [m] robot pre-contact gap (EvalSim and the execution place the robots by it)
push_speed_mps: 0.3                 # [m/s] speed of the intents (the pushes' reference)
intent_rotation_radps: 0.25         # [rad/s] rotation of the turning intents
keep_best: 3                        # [-] (twist, mode) pairs kept per obstacle and gap
