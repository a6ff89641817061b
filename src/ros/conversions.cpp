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

}  // namespace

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
                       const std::string& frame_id, const std::string& classification,
                       gohome::PredictionArray& out) {
  gohome::ObjectPrediction o;
  o.id = p.agent_id;
  o.classification = classification;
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
    lo.classification = o.classification;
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
