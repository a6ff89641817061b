# Autoware's TrackedObject (autoware_auto_perception_msgs), field for field; the UUID
# (unique_identifier_msgs/UUID) is its 16 bytes.
uint8[16] object_id
float32 existence_probability
AutowareObjectClassification[] classification
AutowareTrackedObjectKinematics kinematics
AutowareShape shape
