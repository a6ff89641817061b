# Autoware's TrackedObjects (autoware_auto_perception_msgs): the predictor's input when
# ~input_format is autoware (docs/ros.md).
Header header
AutowareTrackedObject[] objects
