# Autoware's PredictedPath (autoware_auto_perception_msgs), field for field: path[i] is the pose
# at t_now + (i+1) * time_step, in the header frame.
geometry_msgs/Pose[] path
duration time_step
float32 confidence
