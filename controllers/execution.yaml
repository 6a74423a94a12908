# Execution in the world (pichs_drake.execution.supervisor.ExecConfig; the vehicle's speed is
# search.yaml's vehicle_speed_mps) and, in `hardware:`, the LCM station's safety and timing limits
# (pichs_drake.world.lcm_station.HardwareConfig).
time_step_s: 0.005             # [s] world plant step (finer than EvalSim's 10 ms)
sleep_margin_m: 0.05           # [m] world obstacles at rest this clear (plus what the robots close before the next check) of all that moves rest locked (0: off)
tick_s: 0.05                   # [s] the supervisor system's update period
push_horizon_s: 10.0           # [s] longest push
transit_timeout_s: 60.0        # [s] a transit not arrived by then has failed
arrive_tol_m: 0.03             # [m] a robot has arrived at its pre-contact pose
replan_dist_m: 0.3             # [m] deviation from the prediction that triggers a replan
replan_angle_rad: 0.7853981633974483  # [rad] (pi/4)
gap_tol_m: 0.05                # [m] the gap "did not open" when this much short of its prediction
max_replans: 6                 # [-] replans in one run at most
vehicle_dwell_s: 1.0           # [s] the vehicle's reference waits this long at each corner of its corridor
drive_timeout_s: 120.0         # [s] the drive has failed this long after its reference ended
drive_margin_m: 0.02           # [m] the vehicle drives a corridor at least this much wider on each side when one exists
                               #     (at most search.yaml's corridor_margin_m: the goal guarantees no more),
drive_margin_max_m: 0.25       # [m] ... and as wide as one exists up to this (room at the corners)
drive_stop_m: 0.01             # [m] an obstacle half this near the vehicle's way ahead (beyond its radius) stops it: it drives on along a new corridor this much wider than W on each side from there ...
drive_reroutes: 3              # [-] ... at most this many times, else the run fails with the vehicle stopped
park_clearance_m: 0.05         # [m] idle robots keep this clear of the vehicle's swept corridor (one that stopped within arrive_tol_m of that has parked)
park_spots: 8                  # [-] parking spots tried per robot, nearest first, until one has a collision-free path
park_replans: 2                # [-] parkings planned again (from where the robots stopped, to other spots) when one is still in the way
adapt_stuck_fraction: 0.5      # [-] a pushed obstacle that moved less than this fraction of its predicted displacement ...
adapt_mass_factor: 1.5         # [-] ... is believed this much heavier in the replans,
adapt_max_factor: 3.0          # [-] ... up to this multiple of its modelled mass
adapt_global_factor: 1.25      # [-] ... and every other movable obstacle this much heavier (floor friction and the robots' force are common to all boxes; 1: the pushed one alone)
mismatch: 0.0                  # [-] (pichs plan --mismatch) relative perturbation of mass, floor friction and force limit
seed: 0                        # [-] (pichs plan --seed) draws the perturbation's signs
estop_hold_s: 0.5              # [s] after an e-stop the robots are held (zero commands) this long before the run ends
hardware:
  stale_s: 0.25                # [s] a pose older than this is not trusted: its robot gets a zero command
  max_jump_mps: 3.0            # [m/s] a pose moving faster than this between frames is rejected
  max_speed_mps: 0.5           # [m/s] command speed limit on the bus
  max_accel_mps2: 2.0          # [m/s^2] command acceleration limit
  command_period_s: 0.05       # [s] PICHS_CMD publish period (20 Hz)
  estimator_period_s: 0.01     # [s] how often the estimator reads the pose subscriber
