# Class of a tracked or predicted object. The values are gohome::AgentClass's
# (include/gohome/scene.hpp), value for value; any other value is refused as an unknown class.
uint8 UNKNOWN=0
uint8 VEHICLE=1
uint8 PEDESTRIAN=2
uint8 CYCLIST=3
uint8 MOTORCYCLE=4
uint8 BUS=5
uint8 TRUCK=6
uint8 value
