# Overrides of config/predictor.yaml for test_bad_input: every warning logged, no LCM.
warn_throttle: 0.0
lcm_enabled: false
tf_timeout: 0.1
tf_queue_size: 2
# The test sends its messages at irregular wall-clock times (it waits for each answer and log
# line), so the histories have holes wider than the interpolation reach; it tests bad input,
# not young tracks (test_predictor's NewTrackFallsBackUntilItHasMinHistoryStates does).
min_history: 1
