#include "gohome_ros/predictor_nodelet.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <future>
#include <sstream>

#include <boost/make_shared.hpp>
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

// A short fingerprint of the model config, so that /diagnostics tells two models apart.
std::string config_hash(const gohome::ModelConfig& cfg) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : cfg.to_json()) h = (h ^ c) * 1099511628211ull;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h);
  return buf;
}

// How often waiting tracks messages ask tf2 again. Asking, rather than tf2's transformable
// callbacks (tf2_ros::MessageFilter), because a transform inserted while a request registers is
// missed until the next one arrives: in lockstep playback, where the next one waits for this
// prediction, that lost a message (realdata.test).
constexpr double kTfRetryPeriod = 0.002;  // s

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

PredictorNodelet::PredictorNodelet() = default;

PredictorNodelet::~PredictorNodelet() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (prediction_thread_.joinable()) prediction_thread_.join();
}

void PredictorNodelet::onInit() {
  try {
    const Topics topics = read_parameters(getPrivateNodeHandle());
    load_models(getPrivateNodeHandle());
    connect(getNodeHandle(), topics);
    start_diagnostics(getNodeHandle(), getPrivateNodeHandle());
    prediction_thread_ = std::thread(&PredictorNodelet::prediction_loop, this);
  } catch (const std::exception& e) {
    NODELET_FATAL("gohome predictor cannot start: %s", e.what());
    throw;
  }
}

PredictorNodelet::Topics PredictorNodelet::read_parameters(const ros::NodeHandle& pnh) {
  map_frame_param_ = require<std::string>(pnh, "map_frame");
  for (const auto& c : require<std::vector<std::string>>(pnh, "predict_classes")) {
    const gohome::AgentClass cls = gohome::agent_class_from_string(c);
    if (cls == gohome::AgentClass::Unknown)
      throw std::runtime_error("parameter ~predict_classes: '" + c + "' is not a class (vehicle, "
                               "pedestrian, cyclist, motorcycle, bus, truck)");
    predict_classes_.insert(static_cast<int>(cls));
  }
  Topics topics;
  topics.input_format = require<std::string>(pnh, "input_format");
  if (topics.input_format != "gohome" && topics.input_format != "autoware")
    throw std::runtime_error("parameter ~input_format is '" + topics.input_format + "', not gohome or autoware");
  topics.autoware_predictions = require<std::string>(pnh, "autoware_predictions_topic");
  autoware_output_ = !topics.autoware_predictions.empty();
  predict_rate_ = require<double>(pnh, "predict_rate");
  track_timeout_ = require<double>(pnh, "track_timeout");
  tf_timeout_ = require<double>(pnh, "tf_timeout");
  const int tf_queue_size = require<int>(pnh, "tf_queue_size");
  warn_throttle_ = require<double>(pnh, "warn_throttle");
  diagnostic_period_ = require<double>(pnh, "diagnostic_period");
  fallback_warn_share_ = require<double>(pnh, "fallback_warn_share");
  latency_warn_ms_ = require<double>(pnh, "latency_warn_ms");
  if (!(tf_timeout_ >= 0)) throw std::runtime_error("parameter ~tf_timeout must be >= 0");
  if (tf_queue_size < 1) throw std::runtime_error("parameter ~tf_queue_size must be >= 1");
  tf_queue_size_ = static_cast<size_t>(tf_queue_size);
  if (!(diagnostic_period_ > 0)) throw std::runtime_error("parameter ~diagnostic_period must be > 0");
  options_.max_lane_distance = require<double>(pnh, "max_lane_distance");
  options_.parked_speed = require<double>(pnh, "parked_speed");
  options_.min_history = require<int>(pnh, "min_history");
  options_.validate();  // once here, rather than rejecting every prediction later
  publish_markers_ = require<bool>(pnh, "publish_markers");
  marker_lifetime_ = require<double>(pnh, "marker_lifetime");
  if (!(marker_lifetime_ >= 0)) throw std::runtime_error("parameter ~marker_lifetime must be >= 0");
  publish_heatmap_ = require<bool>(pnh, "publish_heatmap");
  heatmap_object_id_ = require<int>(pnh, "heatmap_object_id");
  topics.lcm_enabled = require<bool>(pnh, "lcm_enabled");
  topics.lcm_url = require<std::string>(pnh, "lcm_url");
  topics.lcm_channel = require<std::string>(pnh, "lcm_channel");
  topics.queue_size = require<int>(pnh, "queue_size");
  topics.map = require<std::string>(pnh, "map_topic");
  topics.tracks = require<std::string>(pnh, "tracks_topic");
  topics.predictions = require<std::string>(pnh, "predictions_topic");
  topics.markers = require<std::string>(pnh, "markers_topic");
  topics.map_markers = require<std::string>(pnh, "map_markers_topic");
  topics.heatmap = require<std::string>(pnh, "heatmap_topic");
  topics.processing_time = require<std::string>(pnh, "processing_time_topic");
  topics.latency = require<std::string>(pnh, "latency_topic");
  return topics;
}

void PredictorNodelet::load_models(const ros::NodeHandle& pnh) {
  const auto model_paths = require<std::vector<std::string>>(pnh, "model_paths");
  const auto ensemble_weights = require<std::vector<double>>(pnh, "ensemble_weights");
  if (model_paths.empty()) throw std::runtime_error("parameter ~model_paths is empty");
  const int threads = require<int>(pnh, "threads");
  if (threads < 1) throw std::runtime_error("parameter ~threads must be >= 1");
  predictor_ = std::make_unique<gohome::Predictor>(model_paths, ensemble_weights);
  for (int i = 1; i < threads; ++i)  // one Predictor per thread: each keeps its own buffers
    helpers_.push_back(std::make_unique<gohome::Predictor>(model_paths, ensemble_weights));
  helper_rejected_.resize(helpers_.size());
  const gohome::ModelConfig& cfg = predictor_->config();
  options_.validate(cfg);  // min_history against the model's history
  history_ = std::make_unique<TrackHistory>(gohome::Featurizer::history_needed(cfg), track_timeout_);
  model_file_ = model_paths.front();
  model_config_hash_ = config_hash(cfg);
  std::ostringstream classes;
  for (const auto& c : cfg.classes) classes << c << ' ';
  NODELET_INFO("gohome predictor: model %s (K=%d, %d x %.2f s history, %d x %.2f s future, "
               "classes: %s)", model_paths.front().c_str(), cfg.num_modes, cfg.hist_steps,
               cfg.dt, cfg.future_steps, cfg.dt, classes.str().c_str());
}

void PredictorNodelet::connect(ros::NodeHandle& nh, const Topics& topics) {
  if (topics.lcm_enabled) {
    lcm_ = std::make_unique<LcmMirror>(topics.lcm_url, topics.lcm_channel);
    NODELET_INFO("gohome predictor: LCM mirror on %s channel %s", topics.lcm_url.c_str(),
                 topics.lcm_channel.c_str());
  }
  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
  tf_retry_timer_ = nh.createWallTimer(ros::WallDuration(kTfRetryPeriod), &PredictorNodelet::on_tf_retry,
                                       this, /*oneshot=*/false, /*autostart=*/false);
  predictions_pub_ = nh.advertise<gohome::PredictionArray>(topics.predictions, 10);
  if (publish_markers_) {
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>(topics.markers, 10);
    map_markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>(topics.map_markers, 1, /*latch=*/true);
  }
  if (publish_heatmap_) heatmap_pub_ = nh.advertise<nav_msgs::OccupancyGrid>(topics.heatmap, 2);
  time_pub_ = nh.advertise<std_msgs::Float64>(topics.processing_time, 10);
  latency_pub_ = nh.advertise<std_msgs::Float64>(topics.latency, 10);
  if (autoware_output_)
    autoware_pub_ = nh.advertise<gohome::AutowarePredictedObjects>(topics.autoware_predictions, 10);
  map_sub_ = nh.subscribe(topics.map, 1, &PredictorNodelet::on_map, this);
  if (topics.input_format == "autoware")
    tracks_sub_ = nh.subscribe(topics.tracks, topics.queue_size, &PredictorNodelet::on_autoware_tracks, this);
  else
    tracks_sub_ = nh.subscribe(topics.tracks, topics.queue_size, &PredictorNodelet::on_tracks_received, this);
  if (predict_rate_ > 0)
    timer_ = nh.createTimer(ros::Duration(1.0 / predict_rate_), &PredictorNodelet::on_timer, this);
}

void PredictorNodelet::start_diagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  processing_ms_.reserve(kLatencyWindow);
  latency_ms_.reserve(kLatencyWindow);
  reported_at_ = ros::WallTime::now();
  diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  diagnostics_->setHardwareID("none");
  diagnostics_->add("predictor", this, &PredictorNodelet::diagnose);
  // Wall time: the status must keep coming when /clock stops.
  diagnostics_timer_ = nh.createTimer(ros::Duration(diagnostic_period_),
                                      [this](const ros::TimerEvent&) { diagnostics_->force_update(); });
}

void PredictorNodelet::warn_once(const std::string& cause, const std::string& text) {
  const ros::WallTime now = ros::WallTime::now();
  auto it = last_warning_.find(cause);
  if (it != last_warning_.end() && (now - it->second).toSec() < warn_throttle_) return;
  last_warning_[cause] = now;
  NODELET_WARN("%s", text.c_str());
}

void PredictorNodelet::reject(const std::string& cause, const std::string& text) {
  ++counters_.rejected[cause];
  warn_once("reject:" + cause, text);
}

void PredictorNodelet::on_map(const gohome::LaneletMap::ConstPtr& msg) {
  std::lock_guard<std::mutex> predicting(predict_mutex_);  // waits for a running prediction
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
    const std::vector<gohome::Lanelet> lanelets = to_core(*msg);
    warnings = predictor_->set_map(lanelets);
    for (auto& helper : helpers_) helper->set_map(lanelets);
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
  map_pieces_ = predictor_->graph().pieces().size();
  if (publish_markers_) map_markers_pub_.publish(to_map_markers(*msg));
  if (predictor_->graph().empty())
    NODELET_WARN("map '%s' has no usable lanelets (%zu given): every prediction is the physics "
                 "fallback, flagged as such", msg->source.c_str(), msg->lanelets.size());
  map_frame_ = frame;
  map_source_ = msg->source;
  map_lanelets_ = msg->lanelets.size();
  current_targets_.clear();
  want_prediction_ = false;
  used_since_prediction_ = 0;  // no prediction until tracks come on the new map
  have_map_ = true;
}

void PredictorNodelet::on_tracks_received(const gohome::TrackedObjectArray::ConstPtr& msg) {
  const ros::WallTime received = ros::WallTime::now();
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.tracks_received;
  if (!have_map_) {
    warn_once("nomap", "no map yet on " + map_sub_.getTopic() + ": tracks are not predicted");
    return;
  }
  if (waiting_.size() >= tf_queue_size_) {
    const auto& oldest = waiting_.front().msg;
    reject("no transform", "no transform " + map_frame_ + " <- " + oldest->header.frame_id + " at t=" +
                               std::to_string(oldest->header.stamp.toSec()) + ", and " +
                               std::to_string(tf_queue_size_) + " newer messages wait: oldest dropped");
    waiting_.pop_front();
  }
  waiting_.push_back({msg, received, received + ros::WallDuration(tf_timeout_)});
  release_transformable();
}

void PredictorNodelet::on_autoware_tracks(const gohome::AutowareTrackedObjects::ConstPtr& msg) {
  gohome::TrackedObjectArray::Ptr converted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // The UUIDs of the objects seen lately: a long run must not keep every UUID it ever saw.
    if (uuids_.size() > 4 * msg->objects.size() + 1024) uuids_.clear();
    converted = boost::make_shared<gohome::TrackedObjectArray>(from_autoware(*msg, uuids_));
  }
  on_tracks_received(converted);
}

void PredictorNodelet::on_tf_retry(const ros::WallTimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  release_transformable();
}

void PredictorNodelet::release_transformable() {
  if (!have_map_) waiting_.clear();  // a refused map: nothing to transform into
  const ros::WallTime now = ros::WallTime::now();
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    const auto& msg = it->msg;
    std::string error;
    if (tf_buffer_->canTransform(map_frame_, msg->header.frame_id, msg->header.stamp, &error)) {
      const auto ready = msg;
      const ros::WallTime received = it->received;
      it = waiting_.erase(it);
      on_tracks(ready, received);
    } else if (now >= it->give_up || !ros::ok()) {
      reject("no transform", "no transform " + map_frame_ + " <- " + msg->header.frame_id + " at t=" +
                                 std::to_string(msg->header.stamp.toSec()) + " within " +
                                 std::to_string(tf_timeout_) + " s: tracks message dropped (" + error + ")");
      it = waiting_.erase(it);
    } else {
      ++it;
    }
  }
  if (waiting_.empty()) {
    tf_retry_timer_.stop();
  } else {
    tf_retry_timer_.start();  // no-op when running
  }
}

void PredictorNodelet::on_tracks(const gohome::TrackedObjectArray::ConstPtr& msg, ros::WallTime received) {
  const std::string& sensor_frame = msg->header.frame_id;
  const ros::Time stamp = msg->header.stamp;
  geometry_msgs::TransformStamped map_from_sensor;
  try {  // canTransform said yes, so this does not wait
    map_from_sensor = tf_buffer_->lookupTransform(map_frame_, sensor_frame, stamp);
  } catch (const tf2::TransformException& e) {
    reject("no transform", "no transform " + map_frame_ + " <- " + sensor_frame + " at t=" +
                               std::to_string(stamp.toSec()) + " (" + e.what() + "): tracks message dropped");
    return;
  }

  const double t = stamp.toSec();
  const double previous = history_->last_time();
  // A message that waited for its transform while newer ones went through is late, not a
  // time jump: it is dropped, and the histories stay. A jump back beyond the track timeout is
  // a restarted source (a looping bag), which clears them.
  if (history_->size() > 0 && t < previous && previous - t <= track_timeout_) {
    reject("late message", "tracks message at t=" + std::to_string(t) + " arrived after t=" +
                               std::to_string(previous) + " (late transform?): dropped");
    return;
  }
  if (history_->begin(t) == TrackHistory::Update::TimeWentBackwards)
    warn_once("time:backwards", "time went backwards from " + std::to_string(previous) + " to " +
                                    std::to_string(t) + " (looping bag?): track history cleared");
  ++counters_.tracks_used;
  current_targets_.clear();
  classification_.clear();
  objects_in_map_.clear();
  seen_in_message_.clear();
  for (const auto& raw : msg->objects) ++seen_in_message_[raw.id];
  for (const auto& raw : msg->objects) {
    if (seen_in_message_[raw.id] > 1) {  // which of them is the object cannot be told
      reject("duplicate id", "object " + std::to_string(raw.id) + " appears " +
                                 std::to_string(seen_in_message_[raw.id]) +
                                 " times in one message: all of them skipped");
      continue;
    }
    const gohome::TrackedObject obj = transform_object(raw, map_from_sensor);
    gohome::AgentState state;
    if (auto fault = to_core_state(obj, t, state)) {
      reject(fault->cause, fault->message + ": object skipped");
      continue;
    }
    const std::optional<gohome::AgentClass> known = to_core_class(obj.classification.value);
    if (!known) {
      const std::string value = std::to_string(obj.classification.value);
      warn_once("class:" + value, "object " + std::to_string(obj.id) + " has class value " + value +
                                      ", not a gohome/ObjectClass constant: kept as context, not predicted");
    }
    const gohome::AgentClass cls = known.value_or(gohome::AgentClass::Unknown);
    history_->add(obj.id, cls, obj.dimensions.x, obj.dimensions.y, state);
    classification_[obj.id] = cls;
    if (autoware_output_) objects_in_map_[obj.id] = obj;
    if (cls != gohome::AgentClass::Unknown && predict_classes_.count(static_cast<int>(cls)))
      current_targets_.push_back(obj.id);
  }
  last_stamp_ = stamp;
  last_received_ = received;
  ++used_since_prediction_;
  if (predict_rate_ <= 0) request_prediction();
}

void PredictorNodelet::on_timer(const ros::TimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (have_map_ && used_since_prediction_ > 0) request_prediction();
}

void PredictorNodelet::request_prediction() {
  want_prediction_ = true;
  wake_.notify_one();
}

void PredictorNodelet::prediction_loop() {
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || want_prediction_; });
      if (stopping_) return;
    }
    std::lock_guard<std::mutex> predicting(predict_mutex_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      if (!take_snapshot()) continue;
    }
    try {
      predict_and_publish();
    } catch (const std::exception& e) {  // publishing during shutdown, or a bug: keep serving
      NODELET_ERROR("prediction failed, nothing published: %s", e.what());
    }
  }
}

bool PredictorNodelet::take_snapshot() {
  if (!want_prediction_ || !have_map_) return false;  // a map replaced since the request
  want_prediction_ = false;
  if (predict_rate_ <= 0 && used_since_prediction_ > 1) counters_.superseded += used_since_prediction_ - 1;
  used_since_prediction_ = 0;
  snapshot_.agents = history_->agents();  // assignment: the buffers' capacity is kept
  snapshot_.targets = current_targets_;
  snapshot_.classification = classification_;
  if (autoware_output_) {
    snapshot_.objects_in_map = objects_in_map_;
    snapshot_.uuids = uuids_;
  }
  snapshot_.stamp = last_stamp_;
  snapshot_.received = last_received_;
  snapshot_.t_now = history_->last_time();
  return true;
}

std::vector<gohome::Prediction> PredictorNodelet::predict_targets(double t_now) {
  const std::vector<gohome::Agent>& agents = snapshot_.agents;
  const std::vector<int64_t>& targets = snapshot_.targets;
  const size_t parts = std::min(helpers_.size() + 1, std::max<size_t>(1, targets.size()));
  if (parts == 1) return predictor_->predict(agents, t_now, targets, options_, rejected_);
  // Contiguous slices of the targets, one per Predictor; the calling thread takes the first.
  std::vector<std::vector<int64_t>> slices(parts);
  for (size_t i = 0; i < targets.size(); ++i) slices[i * parts / targets.size()].push_back(targets[i]);
  std::vector<std::future<std::vector<gohome::Prediction>>> others;
  for (size_t k = 1; k < parts; ++k)
    others.push_back(std::async(std::launch::async, [this, &agents, &slices, t_now, k] {
      return helpers_[k - 1]->predict(agents, t_now, slices[k], options_, helper_rejected_[k - 1]);
    }));
  std::vector<gohome::Prediction> preds = predictor_->predict(agents, t_now, slices[0], options_, rejected_);
  for (size_t k = 1; k < parts; ++k) {
    std::vector<gohome::Prediction> more = others[k - 1].get();
    for (auto& p : more) preds.push_back(std::move(p));
    // Every Predictor checks every agent; only a target without a state now is its own.
    for (const auto& r : helper_rejected_[k - 1])
      if (r.cause == gohome::InputFault::NoStateNow) rejected_.push_back(r);
  }
  return preds;
}

void PredictorNodelet::predict_and_publish() {
  const ros::WallTime start = ros::WallTime::now();
  const double t_now = snapshot_.t_now;
  std::vector<gohome::Prediction> preds;
  // A dense heatmap per target costs; only when someone listens.
  options_.return_heatmap = publish_heatmap_ && heatmap_pub_.getNumSubscribers() > 0;
  try {
    preds = predict_targets(t_now);
  } catch (const gohome::InputError& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    warn_once(std::string("predict:") + e.what(),
              std::string("prediction skipped, nothing published: ") + e.what());
    return;
  }
  bool lcm_failed = false;
  {
    // Agents the core refuses are left out of the scene and named; the rest are served.
    std::lock_guard<std::mutex> lock(mutex_);
    for (const gohome::Rejection& r : rejected_)
      reject(gohome::to_string(r.cause), "object " + gohome::to_string(r) + ": not used in this prediction");
  }
  gohome::PredictionArray out;
  // The message's own stamp, not ros::Time(t_now): a double loses the nanoseconds.
  const auto& classes = snapshot_.classification;
  to_msg(preds, predictor_->config().dt, snapshot_.stamp, map_frame_,
         [&classes](int64_t id) {
           const auto it = classes.find(id);
           return it == classes.end() ? gohome::AgentClass::Unknown : it->second;
         }, out);
  out.header.seq = seq_++;  // roscpp numbers a publisher's messages from 0 the same way
  predictions_pub_.publish(out);
  if (lcm_ && !lcm_->publish(out)) lcm_failed = true;
  if (autoware_output_)
    autoware_pub_.publish(to_autoware(out, predictor_->config().dt, snapshot_.objects_in_map, snapshot_.uuids));
  if (publish_markers_) markers_pub_.publish(to_markers(out, marker_lifetime_));
  if (publish_heatmap_) {
    for (const auto& p : preds) {
      if (!p.heatmap || (heatmap_object_id_ >= 0 && p.agent_id != heatmap_object_id_)) continue;
      heatmap_pub_.publish(to_occupancy_grid(*p.heatmap, p.frame, out.header));
      break;
    }
  }
  const ros::WallTime published = ros::WallTime::now();
  std_msgs::Float64 ms, latency;
  ms.data = (published - start).toSec() * 1e3;
  latency.data = (published - snapshot_.received).toSec() * 1e3;
  time_pub_.publish(ms);
  latency_pub_.publish(latency);

  std::lock_guard<std::mutex> lock(mutex_);
  if (lcm_failed) warn_once("lcm:publish", "LCM publish on channel " + lcm_->channel() + " failed");
  ++counters_.predictions;
  counters_.targets += preds.size();
  for (const auto& p : preds) counters_.fallbacks += p.fallback;
  if (latency_ms_.size() < kLatencyWindow) {
    processing_ms_.push_back(ms.data);
    latency_ms_.push_back(latency.data);
  } else {
    processing_ms_[ring_next_] = ms.data;
    latency_ms_[ring_next_] = latency.data;
    ring_next_ = (ring_next_ + 1) % kLatencyWindow;
  }
}

void PredictorNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  std::lock_guard<std::mutex> lock(mutex_);
  using diagnostic_msgs::DiagnosticStatus;
  const ros::WallTime now = ros::WallTime::now();
  const double period = std::max(1e-6, (now - reported_at_).toSec());
  const Counters& c = counters_;
  const Counters& r = reported_;
  const uint64_t targets = c.targets - r.targets, fallbacks = c.fallbacks - r.fallbacks;
  const double fallback_share = targets ? static_cast<double>(fallbacks) / static_cast<double>(targets) : 0.0;
  const double p50 = percentile(latency_ms_, 0.5), p99 = percentile(latency_ms_, 0.99);
  const double processing_p50 = percentile(processing_ms_, 0.5), processing_p99 = percentile(processing_ms_, 0.99);
  std::string rejected_now;
  for (const auto& [cause, n] : c.rejected) {
    const auto it = r.rejected.find(cause);
    const uint64_t since = n - (it == r.rejected.end() ? 0 : it->second);
    if (since) rejected_now += (rejected_now.empty() ? "" : ", ") + cause + ": " + std::to_string(since);
  }

  status.add("model file", model_file_);
  status.add("model config hash", model_config_hash_);
  status.add("map", have_map_ ? map_source_ : std::string("(none)"));
  status.add("map frame", map_frame_);
  status.add("map lanelets", map_lanelets_);
  status.add("map lane pieces", map_pieces_);
  status.addf("tracks rate [Hz]", "%.2f", static_cast<double>(c.tracks_received - r.tracks_received) / period);
  status.addf("prediction rate [Hz]", "%.2f", static_cast<double>(c.predictions - r.predictions) / period);
  status.addf("processing p50 [ms]", "%.2f", processing_p50);
  status.addf("processing p99 [ms]", "%.2f", processing_p99);
  status.addf("latency p50 [ms]", "%.2f", p50);  // tracks message received to predictions published
  status.addf("latency p99 [ms]", "%.2f", p99);
  status.addf("fallback share", "%.3f", fallback_share);
  status.add("targets predicted (total)", c.targets);
  // Not a fault: while a prediction runs, newer messages are stored and only the newest is predicted.
  status.add("tracks stored, not predicted (total)", c.superseded);
  for (const auto& [cause, n] : c.rejected) status.add("rejected (total): " + cause, n);

  if (!have_map_) {
    status.summary(DiagnosticStatus::ERROR, "no map received on " + map_sub_.getTopic());
  } else if (map_pieces_ == 0) {
    status.summary(DiagnosticStatus::ERROR, "map '" + map_source_ + "' has no usable lanelet: "
                                            "every prediction is the physics fallback");
  } else if (c.tracks_received == r.tracks_received) {
    status.summary(DiagnosticStatus::WARN, "no tracks on " + tracks_sub_.getTopic() + " in the last " +
                                           std::to_string(period) + " s");
  } else if (c.tracks_used == r.tracks_used) {
    status.summary(DiagnosticStatus::WARN, "tracks arrive but none was usable (rejected: " +
                                           (rejected_now.empty() ? std::string("none") : rejected_now) + ")");
  } else if (!rejected_now.empty()) {
    status.summary(DiagnosticStatus::WARN, "inputs rejected in the last period: " + rejected_now);
  } else if (targets && fallback_share > fallback_warn_share_) {
    status.summaryf(DiagnosticStatus::WARN, "%.0f %% of the targets got the physics fallback", 100 * fallback_share);
  } else if (p99 > latency_warn_ms_) {
    status.summaryf(DiagnosticStatus::WARN, "prediction latency p99 %.1f ms above %.1f ms", p99, latency_warn_ms_);
  } else {
    status.summary(DiagnosticStatus::OK, "predicting");
  }
  reported_ = counters_;
  reported_at_ = now;
}

}  // namespace gohome_ros

PLUGINLIB_EXPORT_CLASS(gohome_ros::PredictorNodelet, nodelet::Nodelet)
