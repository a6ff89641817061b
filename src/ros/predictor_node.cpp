// The standalone predictor: the same nodelet class, loaded in this process (no pluginlib lookup).
#include <cstdio>
#include <cstring>

#include <boost/function.hpp>
#include <boost/make_shared.hpp>
#include <nodelet/loader.h>
#include <ros/ros.h>

#include "gohome_ros/predictor_nodelet.hpp"

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "predictor_node: the gohome predictor (nodelet gohome/PredictorNodelet) in its own process.\n"
          "Every ~parameter is required and declared, with its default and meaning, in\n"
          "config/predictor.yaml (load it with rosparam); topics and messages: docs/ros.md.\n"
          "  rosrun gohome predictor_node __name:=predictor  (after loading the parameters)\n"
          "  roslaunch gohome predictor.launch               (the nodelet, parameters loaded)\n");
      return 0;
    }
  ros::init(argc, argv, "predictor_node");
  const boost::function<boost::shared_ptr<nodelet::Nodelet>(const std::string&)> create =
      [](const std::string&) { return boost::make_shared<gohome_ros::PredictorNodelet>(); };
  nodelet::Loader loader(create);
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string my_argv;
  if (!loader.load(ros::this_node::getName(), "gohome/PredictorNodelet", remappings, my_argv)) {
    ROS_FATAL("predictor_node: the predictor failed to start (see the error above)");
    return 1;
  }
  ros::spin();
  return 0;
}
