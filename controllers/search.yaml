# PICHS search (pichs_drake.search.pichs.SearchConfig).
time_limit_s: 100.0            # [s] planning budget (wall time)
max_sim_calls: 200             # [-] simulation budget (EvalSim rollouts)
gaps_per_node: 8               # [-] ranked frontier gaps a node may expand (best first, one per pop)
alpha_s_per_J: 0.02            # [s/J] weight of effort in the cost: chi' = chi + dT + alpha dJ
heuristic_weight: 4.0          # [-] f = chi + weight * min_g Cost(g) (1: the paper's; more dives deeper sooner)
presearch: true                # [-] add C_pre (cost to go beyond the gap) to the gap ranking
mode_table: true               # [-] reuse modes through a ModeTable
pose_res_m: 0.05               # [m] states closer than this (and pose_res_rad) are the same state
pose_res_rad: 0.1              # [rad]
max_depth: 10                  # [-] pushes in one plan at most
rollouts_per_round: 2          # [-] candidates rolled out side by side in each round of an expansion (read in order)
workers: 0                     # [-] processes running a round's rollouts (this one and workers - 1 forked ones); 0: one per core
modes_per_obstacle: 3          # [-] (intent, mode) candidates simulated per obstacle and gap, at most
grid_m: 0.1                    # [m] presearch grid
vehicle_speed_mps: 0.5         # [m/s] the vehicle's cruise speed (presearch travel cost)
corridor_margin_m: 0.02        # [m] the goal: a corridor this much wider than W on each side (the vehicle's room)
escape_step_m: 2.0             # [m] a push along a passage (out of a slot, down a corridor, through a door) goes at most this far
escape_reach_m: 6.0            # [m] how far along a passage its way out is looked for
