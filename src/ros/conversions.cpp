#include "gohome_ros/conversions.hpp"

#include <algorithm>
#include <cmath>

#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>

namespace gohome_ros {
namespace {

gohome::Polyline to_polyline(const std::vector<geometry_msgs::Point>& pts) {
  gohome::Polyline out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.emplace_back(p.x, p.y);
  return out;
}

geometry_msgs::Quaternion yaw_to_quaternion(double yaw) {
  tf2::Quaternion q;
  q.setRPY(0, 0, yaw);
  geometry_msgs::Quaternion out;
  out.x = q.x(); out.y = q.y(); out.z = q.z(); out.w = q.w();
  return out;
}

bool finite(double v) { return std::isfinite(v); }

using gohome::AgentClass;
using Label = gohome::AutowareObjectClassification;

// The message constants are the core enum's values (msg/ObjectClass.msg).
static_assert(gohome::ObjectClass::UNKNOWN == static_cast<int>(AgentClass::Unknown) &&
              gohome::ObjectClass::VEHICLE == static_cast<int>(AgentClass::Vehicle) &&
              gohome::ObjectClass::PEDESTRIAN == static_cast<int>(AgentClass::Pedestrian) &&
              gohome::ObjectClass::CYCLIST == static_cast<int>(AgentClass::Cyclist) &&
              gohome::ObjectClass::MOTORCYCLE == static_cast<int>(AgentClass::Motorcycle) &&
              gohome::ObjectClass::BUS == static_cast<int>(AgentClass::Bus) &&
              gohome::ObjectClass::TRUCK == static_cast<int>(AgentClass::Truck),
              "msg/ObjectClass.msg and gohome::AgentClass disagree");

// A planar vector turned by yaw (object frame -> header frame for +yaw).
geometry_msgs::Vector3 rotate(const geometry_msgs::Vector3& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  geometry_msgs::Vector3 out;
  out.x = c * v.x - s * v.y;
  out.y = s * v.x + c * v.y;
  out.z = v.z;
  return out;
}

}  // namespace

std::optional<AgentClass> to_core_class(uint8_t value) {
  if (value > gohome::ObjectClass::TRUCK) return std::nullopt;
  return static_cast<AgentClass>(value);
}

AgentClass to_core_class_or_unknown(uint8_t value) {
  return to_core_class(value).value_or(AgentClass::Unknown);
}

gohome::ObjectClass to_msg_class(AgentClass cls) {
  gohome::ObjectClass out;
  out.value = static_cast<uint8_t>(cls);
  return out;
}

int64_t object_id_from_uuid(const Uuid& uuid) {
  uint64_t id = 0;
  for (int i = 7; i >= 0; --i) id = (id << 8) | uuid[static_cast<size_t>(i)];
  return static_cast<int64_t>(id);
}

Uuid uuid_from_object_id(int64_t id) {
  Uuid out{};
  uint64_t v = static_cast<uint64_t>(id);
  for (size_t i = 0; i < 8; ++i, v >>= 8) out[i] = static_cast<uint8_t>(v & 0xff);
  return out;
}

AgentClass core_class_from_autoware(const std::vector<Label>& labels) {
  const Label* best = nullptr;
  for (const auto& l : labels)
    if (!best || l.probability > best->probability) best = &l;
  if (!best) return AgentClass::Unknown;
  switch (best->label) {
    case Label::CAR: return AgentClass::Vehicle;
    case Label::TRUCK: case Label::TRAILER: return AgentClass::Truck;
    case Label::BUS: return AgentClass::Bus;
    case Label::MOTORCYCLE: return AgentClass::Motorcycle;
    case Label::BICYCLE: return AgentClass::Cyclist;
    case Label::PEDESTRIAN: return AgentClass::Pedestrian;
    default: return AgentClass::Unknown;
  }
}

uint8_t autoware_label(AgentClass cls) {
  switch (cls) {
    case AgentClass::Vehicle: return Label::CAR;
    case AgentClass::Truck: return Label::TRUCK;
    case AgentClass::Bus: return Label::BUS;
    case AgentClass::Motorcycle: return Label::MOTORCYCLE;
    case AgentClass::Cyclist: return Label::BICYCLE;
    case AgentClass::Pedestrian: return Label::PEDESTRIAN;
    case AgentClass::Unknown: break;
  }
  return Label::UNKNOWN;
}

gohome::TrackedObjectArray from_autoware(const gohome::AutowareTrackedObjects& msg,
                                         std::unordered_map<int64_t, Uuid>& uuids) {
  gohome::TrackedObjectArray out;
  out.header = msg.header;
  out.objects.resize(msg.objects.size());
  for (size_t i = 0; i < msg.objects.size(); ++i) {
    const auto& a = msg.objects[i];
    auto& o = out.objects[i];
    o.id = object_id_from_uuid(a.object_id);
    uuids[o.id] = a.object_id;
    o.classification = to_msg_class(core_class_from_autoware(a.classification));
    o.pose = a.kinematics.pose_with_covariance.pose;
    // A bad quaternion gives a NaN yaw here; to_core_state refuses the object for it.
    const double yaw = tf2::getYaw(o.pose.orientation);
    o.twist.linear = rotate(a.kinematics.twist_with_covariance.twist.linear, yaw);
    o.twist.angular = a.kinematics.twist_with_covariance.twist.angular;
    o.dimensions = a.shape.dimensions;
  }
  return out;
}

gohome::AutowarePredictedObjects to_autoware(const gohome::PredictionArray& preds, double dt,
                                             const std::unordered_map<int64_t, gohome::TrackedObject>& objects,
                                             const std::unordered_map<int64_t, Uuid>& uuids) {
  gohome::AutowarePredictedObjects out;
  out.header = preds.header;
  out.objects.resize(preds.objects.size());
  for (size_t i = 0; i < preds.objects.size(); ++i) {
    const auto& p = preds.objects[i];
    auto& a = out.objects[i];
    const auto uuid = uuids.find(p.id);
    a.object_id = uuid != uuids.end() ? uuid->second : uuid_from_object_id(p.id);
    a.existence_probability = 1.0f;
    Label label;
    label.label = autoware_label(to_core_class_or_unknown(p.classification.value));
    label.probability = 1.0f;
    a.classification.push_back(label);
    a.shape.type = gohome::AutowareShape::BOUNDING_BOX;
    const auto obj = objects.find(p.id);
    if (obj != objects.end()) {
      a.kinematics.initial_pose_with_covariance.pose = obj->second.pose;
      const double yaw = tf2::getYaw(obj->second.pose.orientation);
      a.kinematics.initial_twist_with_covariance.twist.linear = rotate(obj->second.twist.linear, -yaw);
      a.kinematics.initial_twist_with_covariance.twist.angular = obj->second.twist.angular;
      a.shape.dimensions = obj->second.dimensions;
    }
    a.kinematics.predicted_paths.resize(p.trajectories.size());
    for (size_t k = 0; k < p.trajectories.size(); ++k) {
      const auto& t = p.trajectories[k];
      auto& path = a.kinematics.predicted_paths[k];
      path.time_step = ros::Duration(dt);
      path.confidence = static_cast<float>(t.probability);
      path.path.reserve(t.poses.size());
      for (const auto& ps : t.poses) path.path.push_back(ps.pose);
    }
  }
  return out;
}

std::vector<gohome::Lanelet> to_core(const gohome::LaneletMap& msg) {
  std::vector<gohome::Lanelet> out(msg.lanelets.size());
  for (size_t i = 0; i < msg.lanelets.size(); ++i) {
    const auto& m = msg.lanelets[i];
    gohome::Lanelet& l = out[i];
    l.id = m.id;
    l.centerline = to_polyline(m.centerline);
    l.left_bound = to_polyline(m.left_bound);
    l.right_bound = to_polyline(m.right_bound);
    l.width = m.width;
    l.predecessors = m.predecessors;
    l.successors = m.successors;
    l.left_neighbors = m.left_neighbors;
    l.right_neighbors = m.right_neighbors;
  }
  return out;
}

gohome::TrackedObject transform_object(const gohome::TrackedObject& obj,
                                       const geometry_msgs::TransformStamped& map_from_sensor) {
  gohome::TrackedObject out = obj;
  tf2::doTransform(obj.pose, out.pose, map_from_sensor);
  // Velocities are free vectors: rotation only (tf2's Vector3 doTransform ignores translation).
  tf2::doTransform(obj.twist.linear, out.twist.linear, map_from_sensor);
  tf2::doTransform(obj.twist.angular, out.twist.angular, map_from_sensor);
  return out;
}

std::optional<ObjectFault> to_core_state(const gohome::TrackedObject& obj, double t,
                                         gohome::AgentState& state) {
  const auto& p = obj.pose.position;
  const auto& q = obj.pose.orientation;
  const auto& v = obj.twist.linear;
  const std::string who = "object " + std::to_string(obj.id);
  // What the core's state does not carry (z, the quaternion) is checked here; the rest by the core.
  if (!finite(p.x) || !finite(p.y) || !finite(p.z))
    return ObjectFault{gohome::to_string(gohome::InputFault::NonFinite), who + " has a non-finite position"};
  if (!finite(q.x) || !finite(q.y) || !finite(q.z) || !finite(q.w))
    return ObjectFault{gohome::to_string(gohome::InputFault::NonFinite), who + " has a non-finite orientation"};
  const double qn = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  if (qn < 1e-6) return ObjectFault{"zero quaternion", who + " has a zero orientation quaternion"};
  state.t = t;
  state.x = p.x;
  state.y = p.y;
  state.yaw = tf2::getYaw(q);
  state.vx = v.x;
  state.vy = v.y;
  state.valid = true;
  gohome::InputFault cause;
  std::string detail;
  if (!gohome::check_state(state, cause, detail) ||
      !gohome::check_size(obj.dimensions.x, obj.dimensions.y, cause, detail))
    return ObjectFault{gohome::to_string(cause), who + ": " + gohome::to_string(cause) + " (" + detail + ")"};
  return std::nullopt;
}

void append_prediction(const gohome::Prediction& p, double dt, const ros::Time& t_now,
                       const std::string& frame_id, AgentClass cls,
                       gohome::PredictionArray& out) {
  gohome::ObjectPrediction o;
  o.id = p.agent_id;
  o.classification = to_msg_class(cls);
  o.fallback = p.fallback;
  o.fallback_reason = p.fallback_reason;
  o.trajectories.resize(p.modes.size());
  for (size_t k = 0; k < p.modes.size(); ++k) {
    const auto& mode = p.modes[k];
    auto& traj = o.trajectories[k];
    traj.probability = mode.probability;
    traj.poses.resize(mode.points.rows());
    double px = p.frame.x, py = p.frame.y, yaw = p.frame.yaw;
    for (Eigen::Index i = 0; i < mode.points.rows(); ++i) {
      const double x = mode.points(i, 0), y = mode.points(i, 1);
      if (std::hypot(x - px, y - py) > 1e-3) yaw = std::atan2(y - py, x - px);  // standing: keep
      auto& ps = traj.poses[i];
      ps.header.frame_id = frame_id;
      ps.header.stamp = t_now + ros::Duration(dt * static_cast<double>(i + 1));
      ps.pose.position.x = x;
      ps.pose.position.y = y;
      ps.pose.position.z = 0;
      ps.pose.orientation = yaw_to_quaternion(yaw);
      px = x;
      py = y;
    }
  }
  out.objects.push_back(std::move(o));
}

visualization_msgs::MarkerArray to_markers(const gohome::PredictionArray& preds, double lifetime) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.header = preds.header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  arr.markers.push_back(clear);
  for (const auto& o : preds.objects) {
    double pmax = 0;
    for (const auto& t : o.trajectories) pmax = std::max(pmax, t.probability);
    int mode = 0;
    for (const auto& t : o.trajectories) {
      visualization_msgs::Marker m;
      m.header = preds.header;
      m.ns = "gohome/" + std::to_string(o.id);
      m.id = mode++;  // trajectories come most probable first
      m.type = visualization_msgs::Marker::LINE_STRIP;
      m.action = visualization_msgs::Marker::ADD;
      m.lifetime = ros::Duration(lifetime);
      m.pose.orientation.w = 1;
      m.scale.x = 0.3;
      const double rel = pmax > 0 ? t.probability / pmax : 0;  // 1 for the most likely mode
      m.color.r = static_cast<float>(o.fallback ? 0.6 : rel);
      m.color.g = static_cast<float>(o.fallback ? 0.6 : 0.2);
      m.color.b = static_cast<float>(o.fallback ? 0.6 : 1 - rel);
      m.color.a = static_cast<float>(0.35 + 0.65 * rel);
      m.points.reserve(t.poses.size());
      for (const auto& ps : t.poses) m.points.push_back(ps.pose.position);
      arr.markers.push_back(std::move(m));
    }
  }
  return arr;
}

visualization_msgs::MarkerArray to_map_markers(const gohome::LaneletMap& map) {
  visualization_msgs::Marker bounds, centers;
  for (auto* m : {&bounds, &centers}) {
    m->header = map.header;
    m->ns = "gohome/map";
    m->type = visualization_msgs::Marker::LINE_LIST;
    m->action = visualization_msgs::Marker::ADD;
    m->pose.orientation.w = 1;
    m->color.a = 1.0f;
  }
  bounds.id = 0;
  bounds.scale.x = 0.15;
  bounds.color.r = bounds.color.g = bounds.color.b = 0.55f;
  centers.id = 1;
  centers.scale.x = 0.08;
  centers.color.r = centers.color.g = centers.color.b = 0.8f;
  auto add = [](visualization_msgs::Marker& m, const std::vector<geometry_msgs::Point>& line) {
    for (size_t i = 1; i < line.size(); ++i) {
      geometry_msgs::Point a = line[i - 1], b = line[i];
      if (!finite(a.x) || !finite(a.y) || !finite(b.x) || !finite(b.y)) continue;  // RViz refuses NaN
      a.z = b.z = 0;
      m.points.push_back(a);
      m.points.push_back(b);
    }
  };
  for (const auto& l : map.lanelets) {
    add(bounds, l.left_bound);
    add(bounds, l.right_bound);
    add(centers, l.centerline);
  }
  visualization_msgs::MarkerArray arr;
  for (auto* m : {&bounds, &centers})
    if (!m->points.empty()) arr.markers.push_back(*m);
  return arr;
}

nav_msgs::OccupancyGrid to_occupancy_grid(const gohome::Heatmap& heatmap, const gohome::Pose2& frame,
                                          const std_msgs::Header& header) {
  const auto& g = heatmap.geometry;
  nav_msgs::OccupancyGrid grid;
  grid.header = header;
  grid.info.map_load_time = header.stamp;
  grid.info.resolution = static_cast<float>(g.resolution);
  grid.info.width = static_cast<uint32_t>(g.cols);   // columns along target +x
  grid.info.height = static_cast<uint32_t>(g.rows);  // rows along target +y
  // Grid origin = the heatmap's lower-left corner, in the map frame, rotated with the target.
  const gohome::Vec2 corner = frame.to_world(gohome::Vec2(g.origin_x, g.origin_y));
  grid.info.origin.position.x = corner.x();
  grid.info.origin.position.y = corner.y();
  grid.info.origin.orientation = yaw_to_quaternion(frame.yaw);
  grid.data.assign(static_cast<size_t>(g.rows) * g.cols, 0);
  float vmax = 0;
  for (int idx : heatmap.support) vmax = std::max(vmax, heatmap.values[idx]);
  if (vmax > 0)
    for (int idx : heatmap.support)
      grid.data[idx] = static_cast<int8_t>(std::lround(100.0 * heatmap.values[idx] / vmax));
  return grid;
}

gohome_lcm::predictions_t to_lcm(const gohome::PredictionArray& msg) {
  gohome_lcm::predictions_t out;
  out.utime = static_cast<int64_t>(msg.header.stamp.toNSec() / 1000);
  out.seq = static_cast<int32_t>(msg.header.seq);
  out.frame_id = msg.header.frame_id;
  out.num_objects = static_cast<int32_t>(msg.objects.size());
  out.objects.resize(msg.objects.size());
  for (size_t i = 0; i < msg.objects.size(); ++i) {
    const auto& o = msg.objects[i];
    auto& lo = out.objects[i];
    lo.id = o.id;
    // LCM keeps the class name: older subscribers read it as they always did.
    lo.classification = gohome::to_string(to_core_class_or_unknown(o.classification.value));
    lo.fallback = o.fallback;
    lo.fallback_reason = o.fallback_reason;
    lo.num_trajectories = static_cast<int32_t>(o.trajectories.size());
    lo.trajectories.resize(o.trajectories.size());
    for (size_t k = 0; k < o.trajectories.size(); ++k) {
      const auto& t = o.trajectories[k];
      auto& lt = lo.trajectories[k];
      lt.probability = t.probability;
      lt.num_poses = static_cast<int32_t>(t.poses.size());
      lt.utime.resize(t.poses.size());
      lt.x.resize(t.poses.size());
      lt.y.resize(t.poses.size());
      lt.yaw.resize(t.poses.size());
      for (size_t j = 0; j < t.poses.size(); ++j) {
        lt.utime[j] = static_cast<int64_t>(t.poses[j].header.stamp.toNSec() / 1000);
        lt.x[j] = t.poses[j].pose.position.x;
        lt.y[j] = t.poses[j].pose.position.y;
        lt.yaw[j] = tf2::getYaw(t.poses[j].pose.orientation);
      }
    }
  }
  return out;
}

}  // namespace gohome_ros
