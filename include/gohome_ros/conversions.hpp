#pragma once
// Message <-> core conversions. The only place that knows both; no prediction math in here.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include "gohome/AutowarePredictedObjects.h"
#include "gohome/AutowareTrackedObjects.h"
#include "gohome/LaneletMap.h"
#include "gohome/ObjectClass.h"
#include "gohome/PredictionArray.h"
#include "gohome/TrackedObject.h"
#include "gohome/TrackedObjectArray.h"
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

// gohome/ObjectClass value -> core class; nullopt for a value that is none of its constants.
std::optional<gohome::AgentClass> to_core_class(uint8_t value);
// The same, with values outside the constants read as Unknown (for output, where the value was
// already checked or only names the class).
gohome::AgentClass to_core_class_or_unknown(uint8_t value);
gohome::ObjectClass to_msg_class(gohome::AgentClass cls);

// Core predictions -> message. Trajectory point i is stamped t_now + (i+1)*dt; its yaw is the
// direction of travel from the previous point (the first from the target's pose).
// `classification(id)` gives each object's gohome::AgentClass.
template <class ClassOf>
void to_msg(const std::vector<gohome::Prediction>& preds, double dt, const ros::Time& t_now,
            const std::string& frame_id, ClassOf classification, gohome::PredictionArray& out);

// RViz: one line strip per trajectory, coloured by probability (red = likely, blue = unlikely;
// grey for the physics fallback), with a DELETEALL first so that objects no longer predicted
// disappear. Each strip's (ns, id) is stable per object and mode: ns "gohome/<object id>", id =
// the mode's rank. Markers expire after `lifetime` s (0 = never), so that they go when the
// predictor stops.
visualization_msgs::MarkerArray to_markers(const gohome::PredictionArray& preds, double lifetime);

// RViz: the lanes of a map, as one LINE_LIST (ns "gohome/map", id 0, never expiring) in the map's
// frame: bounds grey, centerlines (where the message has them) lighter.
visualization_msgs::MarkerArray to_map_markers(const gohome::LaneletMap& map);

// The heatmap of one target as an occupancy grid in the map frame (0..100, scaled to its max).
nav_msgs::OccupancyGrid to_occupancy_grid(const gohome::Heatmap& heatmap, const gohome::Pose2& frame,
                                          const std_msgs::Header& header);

// The LCM mirror of a predictions message: the same content, field for field.
gohome_lcm::predictions_t to_lcm(const gohome::PredictionArray& msg);

// ---- Autoware's layout (msg/Autoware*.msg), the optional input and output of the nodelet ----
using Uuid = boost::array<uint8_t, 16>;
// The object id of a UUID: its first 8 bytes, little-endian. Two UUIDs that share them are one
// id, so the predictor refuses both as a duplicate id rather than mixing their tracks.
int64_t object_id_from_uuid(const Uuid& uuid);
// The UUID of an object that came without one: the id's 8 bytes little-endian, then zeros.
Uuid uuid_from_object_id(int64_t id);
// The most probable label of an Autoware classification list, as a core class (TRAILER is a
// truck, BICYCLE a cyclist; labels beyond PEDESTRIAN and an empty list are Unknown).
gohome::AgentClass core_class_from_autoware(const std::vector<gohome::AutowareObjectClassification>& c);
uint8_t autoware_label(gohome::AgentClass cls);
// Autoware tracked objects -> gohome tracked objects, in the same frame: ids from the UUIDs
// (each id's UUID is stored in `uuids`), the class from the most probable label, the twist
// rotated from the object's own frame (Autoware's convention) into the header frame, and the
// shape's dimensions as the size.
gohome::TrackedObjectArray from_autoware(const gohome::AutowareTrackedObjects& msg,
                                         std::unordered_map<int64_t, Uuid>& uuids);
// Predictions -> Autoware predicted objects. `objects` are the tracked objects the predictions
// answer, in the predictions' frame (the initial pose, twist and shape come from them; the twist
// goes back into the object's own frame); `uuids` gives the UUID of an object that came with
// one (uuid_from_object_id otherwise). Each path is the trajectory's poses, time_step = dt,
// confidence = its probability.
gohome::AutowarePredictedObjects to_autoware(const gohome::PredictionArray& preds, double dt,
                                             const std::unordered_map<int64_t, gohome::TrackedObject>& objects,
                                             const std::unordered_map<int64_t, Uuid>& uuids);

// Implementation detail of to_msg, shared by its instantiations.
void append_prediction(const gohome::Prediction& p, double dt, const ros::Time& t_now,
                       const std::string& frame_id, gohome::AgentClass cls,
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
