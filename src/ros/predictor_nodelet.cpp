#include "gohome_ros/predictor_nodelet.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include <nav_msgs/OccupancyGrid.h>
#include <pluginlib/class_list_macros.hpp>
#include <std_msgs/Float64.h>
#include <visualization_msgs/MarkerArray.h>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome_ros/conversions.hpp"
#include "gohome_ros/lcm_mirror.hpp"

namespace gohome_ros {
namespace {

// Every parameter is declared once, in config/predictor.yaml: a missing one is an error.
template <class T>
T require(const ros::NodeHandle& nh, const std::string& name) {
  T value;
  if (!nh.getParam(name, value))
    throw std::runtime_error("parameter " + nh.resolveName(name) +
                             " is not set (load config/predictor.yaml, see docs/ros.md)");
  return value;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

PredictorNodelet::PredictorNodelet() = default;
PredictorNodelet::~PredictorNodelet() = default;

void PredictorNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  try {
    const auto model_paths = require<std::vector<std::string>>(pnh, "model_paths");
    const auto ensemble_weights = require<std::vector<double>>(pnh, "ensemble_weights");
    map_frame_param_ = require<std::string>(pnh, "map_frame");
    for (const auto& c : require<std::vector<std::string>>(pnh, "predict_classes"))
      predict_classes_.insert(lower(c));
    predict_rate_ = require<double>(pnh, "predict_rate");
    const double track_timeout = require<double>(pnh, "track_timeout");
    tf_timeout_ = require<double>(pnh, "tf_timeout");
    warn_throttle_ = require<double>(pnh, "warn_throttle");
    options_.max_lane_distance = require<double>(pnh, "max_lane_distance");
    options_.parked_speed = require<double>(pnh, "parked_speed");
    options_.validate();  // once here, rather than rejecting every prediction later
    publish_markers_ = require<bool>(pnh, "publish_markers");
    publish_heatmap_ = require<bool>(pnh, "publish_heatmap");
    heatmap_object_id_ = require<int>(pnh, "heatmap_object_id");
    const bool lcm_enabled = require<bool>(pnh, "lcm_enabled");
    const auto lcm_url = require<std::string>(pnh, "lcm_url");
    const auto lcm_channel = require<std::string>(pnh, "lcm_channel");
    const int queue_size = require<int>(pnh, "queue_size");
    const auto map_topic = require<std::string>(pnh, "map_topic");
    const auto tracks_topic = require<std::string>(pnh, "tracks_topic");
    const auto predictions_topic = require<std::string>(pnh, "predictions_topic");
    const auto markers_topic = require<std::string>(pnh, "markers_topic");
    const auto heatmap_topic = require<std::string>(pnh, "heatmap_topic");
    const auto time_topic = require<std::string>(pnh, "processing_time_topic");
    if (model_paths.empty()) throw std::runtime_error("parameter ~model_paths is empty");
    options_.return_heatmap = publish_heatmap_;

    predictor_ = std::make_unique<gohome::Predictor>(model_paths, ensemble_weights);
    const gohome::ModelConfig& cfg = predictor_->config();
    history_ = std::make_unique<TrackHistory>(gohome::Featurizer::history_needed(cfg), track_timeout);
    std::ostringstream classes;
    for (const auto& c : cfg.classes) classes << c << ' ';
    NODELET_INFO("gohome predictor: model %s (K=%d, %d x %.2f s history, %d x %.2f s future, "
                 "classes: %s)", model_paths.front().c_str(), cfg.num_modes, cfg.hist_steps,
                 cfg.dt, cfg.future_steps, cfg.dt, classes.str().c_str());
    if (lcm_enabled) {
      lcm_ = std::make_unique<LcmMirror>(lcm_url, lcm_channel);
      NODELET_INFO("gohome predictor: LCM mirror on %s channel %s", lcm_url.c_str(),
                   lcm_channel.c_str());
    }

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    predictions_pub_ = nh.advertise<gohome::PredictionArray>(predictions_topic, 10);
    if (publish_markers_)
      markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>(markers_topic, 10);
    if (publish_heatmap_) heatmap_pub_ = nh.advertise<nav_msgs::OccupancyGrid>(heatmap_topic, 2);
    time_pub_ = nh.advertise<std_msgs::Float64>(time_topic, 10);
    map_sub_ = nh.subscribe(map_topic, 1, &PredictorNodelet::on_map, this);
    tracks_sub_ = nh.subscribe(tracks_topic, queue_size, &PredictorNodelet::on_tracks, this);
    if (predict_rate_ > 0)
      timer_ = nh.createTimer(ros::Duration(1.0 / predict_rate_), &PredictorNodelet::on_timer, this);
  } catch (const std::exception& e) {
    NODELET_FATAL("gohome predictor cannot start: %s", e.what());
    throw;
  }
}

void PredictorNodelet::warn_once(const std::string& cause, const std::string& text) {
  const ros::WallTime now = ros::WallTime::now();
  auto it = last_warning_.find(cause);
  if (it != last_warning_.end() && (now - it->second).toSec() < warn_throttle_) return;
  last_warning_[cause] = now;
  NODELET_WARN("%s", text.c_str());
}

void PredictorNodelet::on_map(const gohome::LaneletMap::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string& frame = msg->header.frame_id;
  if (frame.empty()) {
    warn_once("map:noframe", "map '" + msg->source + "' has no header.frame_id: ignored");
    return;
  }
  if (!map_frame_param_.empty() && frame != map_frame_param_) {
    warn_once("map:frame:" + frame, "map '" + msg->source + "' is in frame '" + frame +
                                        "' but ~map_frame is '" + map_frame_param_ + "': ignored");
    return;
  }
  const bool replacing = have_map_;
  have_map_ = false;  // until set_map succeeds: never predict on a half-set map
  std::vector<std::string> warnings;
  try {
    warnings = predictor_->set_map(to_core(*msg));
  } catch (const std::exception& e) {
    NODELET_ERROR("map '%s' rejected: %s; no predictions until a valid map arrives",
                  msg->source.c_str(), e.what());
    return;
  }
  const size_t shown = std::min<size_t>(warnings.size(), 10);
  for (size_t i = 0; i < shown; ++i)
    NODELET_WARN("map '%s': %s", msg->source.c_str(), warnings[i].c_str());
  if (warnings.size() > shown)
    NODELET_WARN("map '%s': %zu more warnings", msg->source.c_str(), warnings.size() - shown);
  if (replacing) {
    NODELET_INFO("map replaced: '%s' (%zu lanelets, frame %s), was '%s' (%zu lanelets, frame %s)",
                 msg->source.c_str(), msg->lanelets.size(), frame.c_str(), map_source_.c_str(),
                 map_lanelets_, map_frame_.c_str());
    if (frame != map_frame_) {
      history_->clear();  // histories are stored in the old map frame
      NODELET_INFO("map frame changed from %s to %s: track history cleared", map_frame_.c_str(),
                   frame.c_str());
    }
  } else {
    NODELET_INFO("map '%s': %zu lanelets in frame %s", msg->source.c_str(), msg->lanelets.size(),
                 frame.c_str());
  }
  if (predictor_->graph().empty())
    NODELET_WARN("map '%s' has no usable lanelets (%zu given): every prediction is the physics "
                 "fallback, flagged as such", msg->source.c_str(), msg->lanelets.size());
  map_frame_ = frame;
  map_source_ = msg->source;
  map_lanelets_ = msg->lanelets.size();
  current_targets_.clear();
  pending_ = false;
  have_map_ = true;
}

void PredictorNodelet::on_tracks(const gohome::TrackedObjectArray::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_map_) {
    warn_once("nomap", "no map yet on " + map_sub_.getTopic() + ": tracks are not predicted");
    return;
  }
  const std::string& sensor_frame = msg->header.frame_id;
  const ros::Time stamp = msg->header.stamp;
  geometry_msgs::TransformStamped map_from_sensor;
  // Wall-clock timeout: tf2's own timeout waits on ros::Time, which never ends if /clock stops.
  const ros::WallTime give_up = ros::WallTime::now() + ros::WallDuration(tf_timeout_);
  std::string error;
  while (!tf_buffer_->canTransform(map_frame_, sensor_frame, stamp, &error)) {
    if (ros::WallTime::now() >= give_up || !ros::ok()) {
      warn_once("tf:" + sensor_frame,
                "no transform " + map_frame_ + " <- " + sensor_frame + " at t=" +
                    std::to_string(stamp.toSec()) + " within " + std::to_string(tf_timeout_) +
                    " s: tracks message dropped (" + error + ")");
      return;
    }
    error.clear();
    ros::WallDuration(0.002).sleep();
  }
  map_from_sensor = tf_buffer_->lookupTransform(map_frame_, sensor_frame, stamp);

  const double t = stamp.toSec();
  const double previous = history_->last_time();
  if (history_->begin(t) == TrackHistory::Update::TimeWentBackwards)
    warn_once("time:backwards", "time went backwards from " + std::to_string(previous) + " to " +
                                    std::to_string(t) + " (looping bag?): track history cleared");
  current_targets_.clear();
  classification_.clear();
  for (const auto& raw : msg->objects) {
    const gohome::TrackedObject obj = transform_object(raw, map_from_sensor);
    gohome::AgentState state;
    if (auto why = to_core_state(obj, t, state)) {
      warn_once("bad:" + std::to_string(obj.id), *why + ": object skipped");
      continue;
    }
    const std::string cls_name = lower(obj.classification);
    const gohome::AgentClass cls = gohome::agent_class_from_string(cls_name);
    if (cls == gohome::AgentClass::Unknown && cls_name != "unknown")
      warn_once("class:" + cls_name, "object " + std::to_string(obj.id) + " has unknown class '" +
                                         obj.classification + "': kept as context, not predicted");
    if (classification_.count(obj.id)) {
      warn_once("dup:" + std::to_string(obj.id),
                "object " + std::to_string(obj.id) + " appears twice in one message: last kept");
      current_targets_.erase(std::remove(current_targets_.begin(), current_targets_.end(), obj.id),
                             current_targets_.end());
    }
    history_->add(obj.id, cls, obj.dimensions.x, obj.dimensions.y, state);
    classification_[obj.id] = cls_name;
    if (cls != gohome::AgentClass::Unknown && predict_classes_.count(cls_name))
      current_targets_.push_back(obj.id);
  }
  last_stamp_ = stamp;
  pending_ = true;
  if (predict_rate_ <= 0) predict_and_publish();
}

void PredictorNodelet::on_timer(const ros::TimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (have_map_ && pending_) predict_and_publish();
}

void PredictorNodelet::predict_and_publish() {
  pending_ = false;
  const ros::WallTime start = ros::WallTime::now();
  const double t_now = history_->last_time();
  std::vector<gohome::Prediction> preds;
  try {
    preds = predictor_->predict(history_->agents(), t_now, current_targets_, options_);
  } catch (const gohome::InputError& e) {
    warn_once(std::string("predict:") + e.what(),
              std::string("prediction skipped, nothing published: ") + e.what());
    return;
  } catch (const std::exception& e) {
    NODELET_ERROR("prediction failed, nothing published: %s", e.what());
    return;
  }
  gohome::PredictionArray out;
  // The message's own stamp, not ros::Time(t_now): a double loses the nanoseconds.
  to_msg(preds, predictor_->config().dt, last_stamp_, map_frame_,
         [this](int64_t id) { return classification_[id]; }, out);
  out.header.seq = seq_++;  // roscpp numbers a publisher's messages from 0 the same way
  predictions_pub_.publish(out);
  if (lcm_ && !lcm_->publish(out))
    warn_once("lcm:publish", "LCM publish on channel " + lcm_->channel() + " failed");
  if (publish_markers_) markers_pub_.publish(to_markers(out));
  if (publish_heatmap_) {
    for (const auto& p : preds) {
      if (!p.heatmap || (heatmap_object_id_ >= 0 && p.agent_id != heatmap_object_id_)) continue;
      heatmap_pub_.publish(to_occupancy_grid(*p.heatmap, p.frame, out.header));
      break;
    }
  }
  std_msgs::Float64 ms;
  ms.data = (ros::WallTime::now() - start).toSec() * 1e3;
  time_pub_.publish(ms);
}

}  // namespace gohome_ros

PLUGINLIB_EXPORT_CLASS(gohome_ros::PredictorNodelet, nodelet::Nodelet)
