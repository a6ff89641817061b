# Autoware's PredictedObject (autoware_auto_perception_msgs), field for field.
uint8[16] object_id
float32 existence_probability
AutowareObjectClassification[] classification
AutowarePredictedObjectKinematics kinematics
AutowareShape shape
