# Online push controller (pichs_drake.control.push_mpc.PushMpcConfig).
period_s: 0.05                 # [s] control period (20 Hz)
horizon: 15                    # [-] prediction steps
step_s: 0.1                    # [s] prediction step (looks 1.5 s ahead)
q_position: 100.0              # [1/m^2] weight of position error
q_heading: 2.0                 # [1/rad^2] weight of heading error (low: one pusher trades heading for path)
r_twist: [1.0, 1.0, 0.2]       # [-] weights of deviation from the reference twist (body frame)
press_m: 0.005                 # [m] the robot aims this far inside the face (keeps contact)
k_normal_per_s: 4.0            # [1/s] contact-keeping gain along the normal
k_tangent_per_s: 3.0           # [1/s] gain toward the contact point along the face, before contact
k_tangent_contact_per_s: 2.0   # [1/s] the same once in contact, for slip beyond the dead band
cone_fraction: 0.7             # [-] friction cone used by the model, as a fraction of mu_contact (margin against slip)
tangent_lead_mps: 0.1          # [m/s] in contact, a robot moves along its face at most this much off the face's own motion
slip_deadband_m: 0.05          # [m] slip along the face tolerated in contact; beyond it the robot re-seats
reseat_gap_m: 0.01             # [m] how far off the face a re-seating robot slides back
max_speed_mps: 0.5             # [m/s] robot speed limit
approach_speed_mps: 0.1        # [m/s] closing speed on the face before contact, relative to it (no bumping)
contact_band_m: 0.01           # [m] within this of its contact target a robot counts as in contact
