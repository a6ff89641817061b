# Overrides of config/predictor.yaml for test_bad_input: every warning logged, no LCM.
warn_throttle: 0.0
lcm_enabled: false
tf_timeout: 0.1
tf_queue_size: 2
