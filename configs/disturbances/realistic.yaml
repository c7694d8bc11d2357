# Disturbances of a real office (tamp_chairs.verify.disturbances.DisturbanceOptions; every key
# is optional, the defaults disturb nothing).  Each factor is drawn per chair (the floor: per
# room) uniformly in [1 - spread, 1 + spread], from `seed` and the trial's seed.
#   tamp-chairs execute domains/school.yaml --disturbances configs/disturbances/realistic.yaml
seed: 0
chair_mass_spread: 0.3           # chairs of 6.5 to 12 kg
caster_damping_spread: 0.5       # swivel damping
caster_damping_max_scale: 20.0   # ... and up to 20x more for a sticky chair
wheel_damping_spread: 0.5        # rolling resistance
floor_friction_spread: 0.25      # wheels on the floor: 0.6 to 1.0
start_position_noise_m: 0.05     # perception: the chair stands up to 5 cm off where it was seen
start_yaw_noise_rad: 0.1745      # ... and up to 10 deg
push_probability: 0.3            # a held chair is pushed once in mid-transport ...
push_force_n: 40.0               # ... with 40 N on the seat ...
push_duration_s: 0.3             # ... for 0.3 s, the hands slipping while it lasts
