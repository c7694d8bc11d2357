# Physics verification (tamp_chairs.verify.VerifyOptions); every key is optional and these are
# the defaults.  Load with tamp_chairs.verify.load_verify_options(path).
physics_hz: 120.0            # [Hz]
solver_iterations: 4         # PhysX position iterations
side_push_solver_iterations: 32  # of the robot and the chair it pushes sideways
settle_s: 1.0                # simulated after the plan ends, before judging [s]
# chair: five-star base, five casters (swivel + wheel joints), swivelling seat, backrest
chair_base_mass: 4.0         # [kg]
seat_mass: 3.0
backrest_mass: 2.0
caster_mass: 0.05
wheel_mass: 0.08
leg_radius: 0.215            # column to caster swivel axis [m]
wheel_radius: 0.03           # [m]
caster_trail: 0.025          # [m]
caster_damping: 0.01         # [N m s/rad]
wheel_damping: 0.02          # rolling resistance [N m s/rad]
seat_damping: 0.5
seat_friction: 0.2           # [N m]
wheel_friction: 0.8
body_friction: 0.4
# robot: URDF on a planar x-y-yaw chain, position drives
base_stiffness: 2.0e+6
base_damping: 4.0e+4
base_mass: 60.0              # [kg]
joint_stiffness: 1.0e+5
joint_damping: 2.0e+3
# grasp: drive hand -> backrest (horizontal position and yaw stiff; height, tilt free)
grasp_stiffness: 2.0e+4      # [N/m]
grasp_damping: 8.0e+2
grasp_twist_stiffness: 2.0e+3   # [N m/rad]
grasp_twist_damping: 1.0e+2
# judgement
position_tolerance_m: 0.05
yaw_tolerance_rad: 0.08726646259971647   # 5 deg
tilt_threshold_rad: 0.17453292519943295  # 10 deg
impulse_threshold: 1.0e-3      # [N s] per step
penetration_tolerance_m: 0.002
rest_speed: 0.01               # [m/s]
rest_angular_speed: 0.05       # [rad/s]
contact_every: 3               # physics steps between contact checks
