# Overrides of config/predictor.yaml for test_diagnostics: a fast status, no LCM.
lcm_enabled: false
diagnostic_period: 0.5
warn_throttle: 0.0
