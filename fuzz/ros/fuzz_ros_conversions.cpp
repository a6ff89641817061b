// libFuzzer harness: the nodelet's message path without the ROS runtime. A LaneletMap and a few
// TrackedObjectArray messages built from the input (values from edge cases, times out of order,
// repeated ids, zero quaternions, absurd transforms) go through the same calls as
// PredictorNodelet: to_core -> set_map, transform_object -> to_core_state -> TrackHistory, the
// Predictor with rejections, then to_msg, to_markers and to_lcm. Checked: a rejected object never
// reaches the history, and everything published is finite. Built by scripts/fuzz.sh against the
// catkin workspace's generated message headers (make build first).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "../byte_reader.hpp"
#include "../random_predictor.hpp"
#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/predictor.hpp"
#include "gohome_ros/conversions.hpp"
#include "gohome_ros/track_history.hpp"

namespace {

using gohome::fuzz::ByteReader;

geometry_msgs::Point point(ByteReader& in, double& x, double& y) {
  geometry_msgs::Point p;
  if (in.small(8) == 0) {
    p.x = in.number(100);
    p.y = in.number(100);
  } else {
    x += in.number(8);
    y += in.number(1);
    p.x = x;
    p.y = y;
  }
  p.z = in.flag() ? 0.0 : in.number(5);
  return p;
}

gohome::LaneletMap map_message(ByteReader& in) {
  gohome::LaneletMap m;
  m.header.frame_id = "map";
  m.source = "fuzz";
  for (int n = in.small(7); n > 0; --n) {
    gohome::MapLanelet l;
    l.id = in.small(10);
    double x = in.number(40), y = in.number(10);
    const double y0 = y;
    for (int k = in.small(6); k > 0; --k) l.centerline.push_back(point(in, x, y));
    if (in.flag()) {
      double xl = l.centerline.empty() ? x : l.centerline.front().x, yl = y0 + 1.75;
      double xr = xl, yr = y0 - 1.75;
      for (int k = in.small(6); k > 0; --k) {
        l.left_bound.push_back(point(in, xl, yl));
        l.right_bound.push_back(point(in, xr, yr));
      }
    }
    l.width = in.flag() ? std::nan("") : in.number(4);
    for (auto* links : {&l.predecessors, &l.successors, &l.left_neighbors, &l.right_neighbors})
      for (int k = in.small(3); k > 0; --k) links->push_back(in.small(12) - 1);
    m.lanelets.push_back(l);
  }
  return m;
}

gohome::TrackedObject object(ByteReader& in, double t) {
  gohome::TrackedObject o;
  o.id = in.small(6);
  o.classification.value = static_cast<uint8_t>(in.small(9));  // 7 and 8 are no class
  o.pose.position.x = 10 * t + (in.flag() ? 0.0 : in.number(30));
  o.pose.position.y = in.flag() ? 0.0 : in.number(10);
  o.pose.position.z = in.flag() ? 0.0 : in.number(2);
  const double yaw = in.flag() ? 0.0 : in.number(3);
  o.pose.orientation.z = std::sin(yaw / 2);
  o.pose.orientation.w = in.small(10) == 0 ? 0.0 : std::cos(yaw / 2);
  if (in.small(10) == 0) o.pose.orientation.x = in.number(1);
  o.twist.linear.x = in.flag() ? 10.0 : in.number(40);
  o.twist.linear.y = in.flag() ? 0.0 : in.number(10);
  o.dimensions.x = in.flag() ? 4.5 : in.number(20);
  o.dimensions.y = in.flag() ? 1.8 : in.number(4);
  return o;
}

struct Fixture {
  std::unique_ptr<gohome::Predictor> predictor = gohome::fuzz::random_predictor(5);
};

bool finite(const geometry_msgs::Pose& p) {
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) && std::isfinite(p.orientation.z) &&
         std::isfinite(p.orientation.w);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Fixture fx;
  ByteReader in(data, size);
  const gohome::LaneletMap map = map_message(in);
  fx.predictor->set_map(gohome_ros::to_core(map));
  for (const auto& m : gohome_ros::to_map_markers(map).markers)  // RViz refuses non-finite points
    for (const auto& p : m.points)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) std::abort();
  const gohome::ModelConfig& cfg = fx.predictor->config();
  gohome_ros::TrackHistory history(gohome::Featurizer::history_needed(cfg), 1.0);
  geometry_msgs::TransformStamped map_from_sensor;
  map_from_sensor.transform.translation.x = in.flag() ? 0.0 : in.number(100);
  map_from_sensor.transform.translation.y = in.flag() ? 0.0 : in.number(100);
  const double tf_yaw = in.flag() ? 0.0 : in.number(3);
  map_from_sensor.transform.rotation.z = std::sin(tf_yaw / 2);
  map_from_sensor.transform.rotation.w = std::cos(tf_yaw / 2);

  double t = 100.0;
  std::vector<gohome::Rejection> rejected;
  for (int msg = in.small(14) + 1; msg > 0 && !in.empty(); --msg) {
    t += in.small(6) == 0 ? in.number(1) : 0.1;
    if (!(t >= 0 && t <= 1e9)) t = 100.0;  // a header stamp: ros::Time cannot hold other values
    history.begin(t);
    std::vector<int64_t> targets;
    std::unordered_map<int64_t, gohome::TrackedObject> objects;
    for (int n = in.small(6); n > 0; --n) {
      gohome::TrackedObject raw = object(in, t);
      if (in.flag()) {  // the same object through the Autoware input adapter
        gohome::AutowareTrackedObjects aw;
        aw.objects.resize(1);
        aw.objects[0].object_id = gohome_ros::uuid_from_object_id(raw.id);
        aw.objects[0].kinematics.pose_with_covariance.pose = raw.pose;
        aw.objects[0].kinematics.twist_with_covariance.twist = raw.twist;
        aw.objects[0].shape.dimensions = raw.dimensions;
        std::unordered_map<int64_t, gohome_ros::Uuid> uuids;
        const auto back = gohome_ros::from_autoware(aw, uuids);
        if (back.objects.size() != 1 || back.objects[0].id != raw.id) std::abort();
        raw = back.objects[0];
      }
      const gohome::TrackedObject obj = gohome_ros::transform_object(raw, map_from_sensor);
      gohome::AgentState state;
      if (auto fault = gohome_ros::to_core_state(obj, t, state)) {
        if (fault->cause.empty() || fault->message.find("object") == std::string::npos) std::abort();
        continue;
      }
      history.add(obj.id, gohome::AgentClass::Vehicle, obj.dimensions.x, obj.dimensions.y, state);
      targets.push_back(obj.id);
      objects[obj.id] = obj;
    }
    std::vector<gohome::Prediction> preds;
    try {
      preds = fx.predictor->predict(history.agents(), t, targets, gohome::PredictOptions{}, rejected);
    } catch (const gohome::InputError&) {
      continue;
    }
    // Every state in the history passed to_core_state, so the core refuses none for its values.
    for (const auto& r : rejected)
      if (r.cause == gohome::InputFault::NonFinite || r.cause == gohome::InputFault::OutOfBounds) std::abort();
    gohome::PredictionArray out;
    gohome_ros::to_msg(preds, cfg.dt, ros::Time(t), "map", [](int64_t) { return gohome::AgentClass::Vehicle; }, out);
    for (const auto& o : out.objects)
      for (const auto& tr : o.trajectories)
        for (const auto& p : tr.poses)
          if (!finite(p.pose)) std::abort();
    gohome_ros::to_markers(out, 1.0);
    gohome_ros::to_lcm(out);
    const auto aw = gohome_ros::to_autoware(out, cfg.dt, objects, {});
    for (const auto& o : aw.objects)
      for (const auto& path : o.kinematics.predicted_paths)
        for (const auto& p : path.path)
          if (!finite(p)) std::abort();
  }
  return 0;
}
