# Override of config/predictor.yaml for burst.test: no LCM, and a subscriber queue that holds the
# whole burst, so that no message is lost before the nodelet sees it (what is tested is what the
# nodelet does with them).
lcm_enabled: false
queue_size: 40
