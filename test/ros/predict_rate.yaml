# Overrides of config/predictor.yaml for test_predict_rate: predictions on a 2 Hz (sim time)
# timer; every target on the physics fallback (its first point is where the object will be, so
# the test sees which tracks message a prediction used); every warning logged (the test's marker
# object, NaN, logs one line per processed tracks message); no LCM.
predict_rate: 2.0
max_lane_distance: 0.0
warn_throttle: 0.0
lcm_enabled: false
