# Autoware's PredictedObjects (autoware_auto_perception_msgs): the predictions in Autoware's
# layout, on ~autoware_predictions_topic when it is set (docs/ros.md).
Header header
AutowarePredictedObject[] objects
