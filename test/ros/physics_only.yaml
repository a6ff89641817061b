# Override of config/predictor.yaml for the regression test's independent check: every target
# takes the physics fallback (no target is within 0 m of a lane centreline point), no LCM.
max_lane_distance: 0.0
lcm_enabled: false
# In lockstep the transform is on /tf before the tracks message; a long wait only matters on a
# loaded machine, where the tracks may overtake it (a dropped message would be a lockstep timeout).
tf_timeout: 2.0
tf_queue_size: 20
