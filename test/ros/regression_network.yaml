# Override of config/predictor.yaml for the network predictor of the regression test: no LCM,
# and a long wait for the transform (published before the tracks message, but on a loaded
# machine the tracks may overtake it; a dropped message would be a lockstep timeout).
lcm_enabled: false
tf_timeout: 2.0
tf_queue_size: 20
