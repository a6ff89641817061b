# Override of config/predictor.yaml for autoware_adapter.test: Autoware layout in and out.
lcm_enabled: false
input_format: autoware
autoware_predictions_topic: gohome/autoware/predicted_objects
