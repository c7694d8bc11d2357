# One large push on every held chair in mid-transport (80 N for 0.3 s, the hands slipping).
seed: 0
push_probability: 1.0
push_force_n: 80.0
push_duration_s: 0.3
