# Autoware's TrackedObjectKinematics (autoware_auto_perception_msgs), field for field.
# The pose is in the header frame; the twist, as in Autoware, in the object's own frame
# (linear.x along its heading).
uint8 UNAVAILABLE=0
uint8 SIGN_UNKNOWN=1
uint8 AVAILABLE=2
geometry_msgs/PoseWithCovariance pose_with_covariance
geometry_msgs/TwistWithCovariance twist_with_covariance
geometry_msgs/AccelWithCovariance acceleration_with_covariance
uint8 orientation_availability
bool is_stationary
