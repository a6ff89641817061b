# One tracked object, in the frame of the TrackedObjectArray header.
int64 id
ObjectClass classification       # ObjectClass.VEHICLE, .PEDESTRIAN, ...
geometry_msgs/Pose pose          # position and heading (yaw of the orientation)
geometry_msgs/Twist twist        # linear velocity in the header frame (not the body frame)
geometry_msgs/Vector3 dimensions # x = length, y = width, z = height (m)
