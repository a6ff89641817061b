# Runtime parameters of the gohome predictor (nodelet gohome/PredictorNodelet and predictor_node).
# Every parameter is read from here; the code has no defaults of its own and refuses to start
# without one. The model's own settings (history/future steps, dt, K, heatmap geometry, top_k,
# sampler radius, classes the network covers) travel inside the weights file and are not here.

# Weights files (safetensors). Several are ensembled by weighted heatmap averaging.
model_paths: ["$(find gohome)/models/gohome_interaction.safetensors"]
# One weight per model, normalised; [] = equal weights.
ensemble_weights: []

# Frame the map must be in; "" = whatever frame the map message says (its header.frame_id).
# Tracks are transformed into the map's frame and predictions are published in it.
map_frame: ""
# A tracks message waits, without blocking anything, until the map <- sensor transform at its
# stamp is known: at most tf_timeout wall-clock seconds (tf2's own timeouts wait on ros::Time,
# which stands still when /clock stops), and at most tf_queue_size messages at once (one more
# pushes the oldest out). A message dropped either way gets a (throttled) warning.
tf_timeout: 0.2
tf_queue_size: 5

# Object classes to predict, by the names of gohome/ObjectClass's constants in lower case
# (vehicle, pedestrian, cyclist, motorcycle, bus, truck; another name stops the node). Others are
# kept as context agents. Classes the model does not cover get the physics fallback, flagged.
predict_classes: ["vehicle", "truck", "bus", "motorcycle"]
# Threads that predict the targets of one message in parallel (>= 1). Each holds its own
# Predictor (weights and map: memory grows with it); the targets are split in order, so the output
# is the same for any value.
threads: 1
# Predictions per second on a timer (sim time aware); 0 = predict on every tracks message (when
# one arrives while a prediction runs, the next prediction starts from the newest; all are stored).
predict_rate: 0.0
# Seconds after which a track not seen again is forgotten.
track_timeout: 1.0
# A target farther than this from every lane gets the physics fallback (m, >= 0).
max_lane_distance: 10.0
# A target slower than this (m/s) and farther than the model's raster_width / 2 from every lane
# gets the physics fallback: a car parked off the lanes, which the lane-raster heatmap cannot
# hold (m/s, >= 0; 0 = off). A negative or NaN value of either stops the start, naming it.
parked_speed: 0.5
# A target with fewer valid states than this in the model's history window (now, now - dt, ...)
# gets the physics fallback: a track that has just appeared. The bundled model learnt from full
# histories: on validation windows cut to 7 states it did worse than the fallback at two of three
# locations, with 8 better at all (bench/short_history.py, docs/architecture.md). 1 = off; at
# most the model's hist_steps (10).
min_history: 8

# Repeated warnings of one cause (one object, one frame, ...) are logged at most every this many s.
warn_throttle: 10.0

# /diagnostics (diagnostic_updater): the status is published every this many s (also read by
# the updater itself). ERROR without a usable map; WARN when no tracks came in the period, none
# was usable, inputs were rejected in the period, more than fallback_warn_share of the targets got
# the physics fallback, or the p99 latency (tracks message received to predictions published,
# last 200 predictions) is above latency_warn_ms.
diagnostic_period: 1.0
fallback_warn_share: 0.5
latency_warn_ms: 100.0
# Subscriber queue of the tracks topic. Storing a message takes well under a millisecond (the
# predictions run on their own thread), so this only has to absorb bursts.
queue_size: 5

# Topics. Relative names resolve in the node's namespace (/gohome/map for a node at the root),
# under gohome/ so that they never meet map_server's /map or another node's tracks; launch files
# remap or override them.
map_topic: gohome/map                           # gohome/LaneletMap, latched
tracks_topic: gohome/tracks                     # gohome/TrackedObjectArray (input_format gohome)
                                                # or gohome/AutowareTrackedObjects (autoware)
predictions_topic: gohome/predictions           # gohome/PredictionArray
markers_topic: gohome/predictions/markers       # visualization_msgs/MarkerArray (RViz)
map_markers_topic: gohome/map/markers           # the map's lanes for RViz, latched (with publish_markers)
heatmap_topic: gohome/predictions/heatmap       # nav_msgs/OccupancyGrid, when publish_heatmap
processing_time_topic: gohome/predictions/processing_time  # std_msgs/Float64, ms per prediction cycle
latency_topic: gohome/predictions/latency       # std_msgs/Float64, ms from the tracks message
                                                # received to its predictions published
# What the tracks topic carries: gohome (gohome/TrackedObjectArray) or autoware
# (gohome/AutowareTrackedObjects: Autoware's TrackedObjects layout; ids from the UUIDs, the twist
# in the object's frame).
input_format: gohome
# The predictions also in Autoware's PredictedObjects layout (gohome/AutowarePredictedObjects) on
# this topic; "" = off. The UUIDs of Autoware input come back unchanged.
autoware_predictions_topic: ""

# RViz markers: one line strip per trajectory, coloured by probability (ns "gohome/<object id>",
# id = mode rank: stable per object and mode).
publish_markers: true
# Seconds a marker stays without being renewed (0 = until deleted): predictions vanish from RViz
# when the predictor stops.
marker_lifetime: 1.0
# Heatmap of one target as an occupancy grid in the map frame. Computed only while the topic
# has a subscriber (it costs a dense heatmap per target).
publish_heatmap: false
# Which object's heatmap to publish; -1 = the first predicted object.
heatmap_object_id: -1

# LCM mirror of the predictions (lcm_types/gohome_predictions.lcm).
lcm_enabled: true
lcm_url: "udpm://239.255.76.67:7667?ttl=0"
lcm_channel: GOHOME_PREDICTIONS
