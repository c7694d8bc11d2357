# A held chair turned at the empty turn rate (0.6 rad/s, the timing until 2026-12-18; the
# default is motion.turn_rate_held 0.3):
#   tamp-chairs solve domains/face_to_face.yaml --seed 11 --config configs/planning/held_turn_0_6.yaml
motion: {turn_rate_held: 0.6}
