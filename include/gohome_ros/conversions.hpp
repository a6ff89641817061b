#pragma once
// Message <-> core conversions. The only place that knows both; no prediction math in here.
#include <optional>
#include <string>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include "gohome/LaneletMap.h"
#include "gohome/PredictionArray.h"
#include "gohome/TrackedObject.h"
#include "gohome/predictor.hpp"
#include "gohome_lcm/predictions_t.hpp"

namespace gohome_ros {

// Map message -> core lanelets (z dropped). Bad geometry is left to LaneGraph::build, which
// skips and names unusable lanelets.
std::vector<gohome::Lanelet> to_core(const gohome::LaneletMap& msg);

// One object moved into the map frame by `map_from_sensor` (pose and velocity vector).
gohome::TrackedObject transform_object(const gohome::TrackedObject& obj,
                                       const geometry_msgs::TransformStamped& map_from_sensor);

// Why an object cannot be used: `cause` is fixed per kind of fault (for counting and for
// logging once per cause), `message` names the object and the value.
struct ObjectFault {
  std::string cause;
  std::string message;
};
// An object (already in the map frame) as a core state at time t. Returns the fault when the
// object cannot be used: a non-finite pose, a zero quaternion, or a state or size that fails the
// core's input checks (gohome/input_check.hpp: the same bounds as every other input path).
std::optional<ObjectFault> to_core_state(const gohome::TrackedObject& obj, double t,
                                         gohome::AgentState& state);

// Core predictions -> message. Trajectory point i is stamped t_now + (i+1)*dt; its yaw is the
// direction of travel from the previous point (the first from the target's pose).
// `classification(id)` gives each object's class string.
template <class ClassOf>
void to_msg(const std::vector<gohome::Prediction>& preds, double dt, const ros::Time& t_now,
            const std::string& frame_id, ClassOf classification, gohome::PredictionArray& out);

// RViz: one line strip per trajectory, coloured by probability (red = likely, blue = unlikely;
// grey for the physics fallback), with a DELETEALL first so that objects no longer predicted
// disappear. Each strip's (ns, id) is stable per object and mode: ns "gohome/<object id>", id =
// the mode's rank. Markers expire after `lifetime` s (0 = never), so that they go when the
// predictor stops.
visualization_msgs::MarkerArray to_markers(const gohome::PredictionArray& preds, double lifetime);

// The heatmap of one target as an occupancy grid in the map frame (0..100, scaled to its max).
nav_msgs::OccupancyGrid to_occupancy_grid(const gohome::Heatmap& heatmap, const gohome::Pose2& frame,
                                          const std_msgs::Header& header);

// The LCM mirror of a predictions message: the same content, field for field.
gohome_lcm::predictions_t to_lcm(const gohome::PredictionArray& msg);

// Implementation detail of to_msg, shared by its instantiations.
void append_prediction(const gohome::Prediction& p, double dt, const ros::Time& t_now,
                       const std::string& frame_id, const std::string& classification,
                       gohome::PredictionArray& out);

template <class ClassOf>
void to_msg(const std::vector<gohome::Prediction>& preds, double dt, const ros::Time& t_now,
            const std::string& frame_id, ClassOf classification, gohome::PredictionArray& out) {
  out.header.stamp = t_now;
  out.header.frame_id = frame_id;
  out.objects.clear();
  out.objects.reserve(preds.size());
  for (const auto& p : preds) append_prediction(p, dt, t_now, frame_id, classification(p.agent_id), out);
}

}  // namespace gohome_ros
