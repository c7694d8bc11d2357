# No disturbance: execute gives what the plain physics check gives.
seed: 0
