# PICHS search (pichs_drake.search.pichs.SearchConfig) and, in `evalsim:`, the rules of the EvalSim
# rollouts that validate its candidates (pichs_drake.evalsim.rules.EvalSimConfig; the execution
# pushes by the same stop rules).
time_limit_s: 100.0            # [s] planning budget (wall time)
max_sim_calls: 5000            # [-] simulation budget (EvalSim rollouts): the time limit binds first
gaps_per_node: 8               # [-] ranked frontier gaps a node may expand (best first, one per pop)
alpha_s_per_J: 0.02            # [s/J] weight of effort in the cost: chi' = chi + dT + alpha dJ
heuristic_weight: 4.0          # [-] f = chi + weight * min_g Cost(g) (1: the paper's; more dives deeper sooner)
presearch: true                # [-] add C_pre (cost to go beyond the gap) to the gap ranking
mode_table: true               # [-] reuse modes through a ModeTable
pose_res_m: 0.05               # [m] states closer than this (and pose_res_rad) are the same state
pose_res_rad: 0.1              # [rad]
max_depth: 24                  # [-] pushes in one plan at most (clutter of 30-45 obstacles takes 10-15)
rollouts_per_round: 2          # [-] candidates rolled out side by side in each round of an expansion (read in order)
workers: 0                     # [-] processes running a round's rollouts (this one and workers - 1 forked ones); 0: one per core
modes_per_obstacle: 3          # [-] (intent, mode) candidates simulated per obstacle and gap, at most
grid_m: 0.1                    # [m] presearch grid
vehicle_speed_mps: 0.4         # [m/s] the vehicle's cruise speed: the presearch's travel cost and the execution's drive
failure_memo_m: 1.0            # [m] a failed push is not simulated again while the obstacle, the movables and idle robots within this of it are where they were (0: off)
corridor_margin_m: 0.02        # [m] the goal: a corridor this much wider than W on each side (the vehicle's room)
escape_step_m: 2.0             # [m] a push along a passage (out of a slot, down a corridor, through a door) goes at most this far
escape_reach_m: 6.0            # [m] how far along a passage its way out is looked for
concurrent_pushes: true        # [-] consecutive pushes with disjoint sub-teams and swept regions run at the same time (stages)
concurrent_margin_m: 0.3       # [m] the swept regions (moved obstacles, transits, pushing poses) of one stage's pushes stay this far apart
concurrent_joint_m: 1.0        # [m] closer than this, one EvalSim rollout of the stage's pushes together must reproduce each success
idle_slack_m: 0.5              # [m] a push takes robots that did not push last if their longest transit is no longer than the nearest's + what they cover while the last push runs + this (< 0: nearest)
repair: true                   # [-] a replan first rolls out the rest of the plan again from the observed state and keeps it if it still opens the corridor
widen: true                    # [-] when the queue runs dry, lanes stopped at their first validated push go on to their next (false: infeasible then)
defer_unbalanced: false        # [-] candidates whose mode cannot balance the floor friction wait for the widening (not rolled out when their gap is expanded): heavy clutter
chain_pushes: true             # [-] when every push of an expanded gap's obstacles failed, push the movable neighbours in their way off it first
chain_blockers: 2              # [-] ... at most this many neighbours per expansion
evalsim:
  time_step_s: 0.01            # [s] plant step of rollouts
  horizon_s: 8.0               # [s] longest push
  chunk_s: 0.05                # [s] the stop rules (gap, contact, stall) are checked this often: every control period
  slow_check_s: 0.25           # [s] ... and those that need the whole scene (an obstacle left the room, the passage beyond open)
  contact_lost_s: 0.3          # [s] a push whose contacts were off their faces this long has lost them
  stall_window_s: 0.75         # [s] the pushed obstacle must have moved in this window (the robots close their standoff in the first 0.4-0.45 s) ...
  stall_move_m: 0.01           # [m] ... by at least this much, else it stalled
  safety_margin_m: 0.1         # [m] the gap must reach W + this
  min_widening_m: 0.05         # [m] otherwise success needs this much widening in a push held to the horizon ...
  partial_widening_m: 0.1      # [m] ... or this much in one cut short (contact lost, stalled)
  contact_tol_m: 0.03          # [m] a robot this far off its face (or slipped this much beyond the slip dead band) lost contact
  settle_s: 0.5                # [s] settling after the push at most ...
  settle_check_s: 0.1          # [s] ... checked this often: it ends when every body is at rest
  rest_speed: 0.01             # [m/s, rad/s] at rest: every joint speed below this
  near_m: 0.3                  # [m] simulate only obstacles this close to the pushed one or the gap's other side (0: all)
  guard_m: 0.05                # [m] ... and add an obstacle once a moving body comes this close to it
  guard_retries: 8             # [-] hand over this many times to a diagram with the approached ones, then the whole scene
