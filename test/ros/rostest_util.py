"""Helpers shared by the gohome rostest scripts: a hand-made straight road, tracks on it, and a
collector of /rosout lines. Expected values in the tests are computed from these inputs, never
from the predictor."""
import math
import os
import sys
import threading
import time

import rospy
from geometry_msgs.msg import Point
from rosgraph_msgs.msg import Log

from gohome.msg import LaneletMap, MapLanelet, TrackedObject, TrackedObjectArray

sys.path.insert(0, os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "scripts"))
from gohome_ros_io import class_values  # noqa: E402  (one table of class names, from ObjectClass)

LANE_WIDTH = 3.5


def straight_road_map(frame="map", length=200.0, lanes=2, source="test straight road"):
    """`lanes` parallel lanelets along +x from x=-length/2, 3.5 m apart, centred on y = 0, 3.5, ..."""
    msg = LaneletMap()
    msg.header.frame_id = frame
    msg.source = source
    for k in range(lanes):
        m = MapLanelet()
        m.id = 100 + k
        y = k * LANE_WIDTH
        xs = [-length / 2 + i * length / 20 for i in range(21)]
        m.centerline = [Point(x=x, y=y, z=0.0) for x in xs]
        m.left_bound = [Point(x=x, y=y + LANE_WIDTH / 2, z=0.0) for x in xs]
        m.right_bound = [Point(x=x, y=y - LANE_WIDTH / 2, z=0.0) for x in xs]
        m.width = float("nan")
        if k > 0:
            m.right_neighbors = [100 + k - 1]
        if k + 1 < lanes:
            m.left_neighbors = [100 + k + 1]
        msg.lanelets.append(m)
    return msg


def class_name(value):
    """gohome/ObjectClass value -> lower-case name (what the LCM mirror carries)."""
    names = {v: k for k, v in class_values().items()}
    return names.get(value, "unknown")


def obj(oid, x, y, yaw=0.0, v=10.0, cls="vehicle"):
    """A tracked object; cls is a class name (vehicle, ...) or an ObjectClass value."""
    o = TrackedObject()
    o.id = oid
    if isinstance(cls, str):
        cls = class_values()[cls]
    o.classification.value = cls
    o.pose.position.x, o.pose.position.y = x, y
    o.pose.orientation.z, o.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    o.twist.linear.x, o.twist.linear.y = v * math.cos(yaw), v * math.sin(yaw)
    o.dimensions.x, o.dimensions.y, o.dimensions.z = 4.5, 1.8, 1.5
    return o


def tracks(stamp, frame, objects):
    msg = TrackedObjectArray()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.objects = list(objects)
    return msg


class RosoutCollector:
    """Every /rosout_agg line (and /rosout, for nodes whose aggregation is late)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.lines = []
        self._seen = set()
        rospy.Subscriber("/rosout_agg", Log, self._cb, queue_size=1000)
        rospy.Subscriber("/rosout", Log, self._cb, queue_size=1000)

    def _cb(self, m):
        key = (m.name, m.header.stamp.to_nsec(), m.msg)
        with self.lock:
            if key not in self._seen:
                self._seen.add(key)
                self.lines.append((m.level, m.name, m.msg))

    def matching(self, text):
        with self.lock:
            return [l for l in self.lines if text in l[2]]

    def wait_for(self, text, timeout=10.0):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            found = self.matching(text)
            if found:
                return found
            time.sleep(0.05)
        return []


class Recorder:
    """Keeps every message of a topic. With set_ack(topic), it also publishes a std_msgs/Header
    with each message's stamp once the message is kept: scenario_player's lockstep can wait on
    that (the player then goes on only once the test itself has the message)."""

    def __init__(self, topic, cls):
        self.lock = threading.Lock()
        self.msgs = []
        self.ack = None
        # A large buff_size: rospy reads big messages (predictions are ~100 kB) much faster.
        self.sub = rospy.Subscriber(topic, cls, self._cb, queue_size=100, buff_size=1 << 24)

    def set_ack(self, topic):
        from std_msgs.msg import Header
        self.ack = rospy.Publisher(topic, Header, queue_size=100)

    def _cb(self, m):
        with self.lock:
            self.msgs.append(m)
        if self.ack is not None:
            from std_msgs.msg import Header
            self.ack.publish(Header(stamp=m.header.stamp))

    def wait_count(self, n, timeout=10.0):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            with self.lock:
                if len(self.msgs) >= n:
                    return True
            time.sleep(0.02)
        return False

    def with_stamp(self, stamp):
        with self.lock:
            return [m for m in self.msgs if m.header.stamp == stamp]

    def wait_stamp(self, stamp, timeout=10.0):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            found = self.with_stamp(stamp)
            if found:
                return found[0]
            time.sleep(0.02)
        return None


def wait_connections(pub, n=1, timeout=15.0):
    end = time.time() + timeout
    while pub.get_num_connections() < n and time.time() < end and not rospy.is_shutdown():
        time.sleep(0.05)
    return pub.get_num_connections() >= n


def check_prediction_structure(tc, msg, K, dt, frame):
    """Shape and bookkeeping every prediction must satisfy, whatever the weights."""
    tc.assertEqual(msg.header.frame_id, frame)
    for o in msg.objects:
        tc.assertEqual(len(o.trajectories), K, f"object {o.id}")
        probs = [t.probability for t in o.trajectories]
        tc.assertAlmostEqual(sum(probs), 1.0, places=4, msg=f"object {o.id}")
        tc.assertEqual(probs, sorted(probs, reverse=True), f"object {o.id}")
        if o.fallback:
            tc.assertTrue(o.fallback_reason, f"object {o.id}: fallback without reason")
        for t in o.trajectories:
            tc.assertGreater(len(t.poses), 0)
            for i, ps in enumerate(t.poses):
                tc.assertAlmostEqual((ps.header.stamp - msg.header.stamp).to_sec(), (i + 1) * dt,
                                     places=5)
                tc.assertTrue(math.isfinite(ps.pose.position.x) and math.isfinite(ps.pose.position.y))


def model_config(path):
    """The gohome::ModelConfig stored in a safetensors weights file (its __metadata__)."""
    import json
    import struct
    with open(path, "rb") as f:
        (n,) = struct.unpack("<Q", f.read(8))
        header = json.loads(f.read(n))
    return json.loads(header["__metadata__"]["gohome_config"])


def sha256(path):
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class LogCounter:
    """Counts the /rosout lines (not /rosout_agg: each line once) that contain `text`. Unlike
    RosoutCollector it keeps identical lines: a line logged once per message is counted per message."""

    def __init__(self, text):
        self.text = text
        self.cond = threading.Condition()
        self.count = 0
        rospy.Subscriber("/rosout", Log, self._cb, queue_size=1000)

    def _cb(self, m):
        if self.text in m.msg:
            with self.cond:
                self.count += 1
                self.cond.notify_all()

    def wait_count(self, n, timeout=10.0):
        end = time.time() + timeout
        with self.cond:
            while self.count < n and not rospy.is_shutdown():
                left = end - time.time()
                if left <= 0:
                    break
                self.cond.wait(min(left, 0.1))
            return self.count >= n


class PredictorInputs:
    """What a test drives a predictor with: latched /gohome/map, /gohome/tracks (of tracks_type)
    and a static transform map -> odom (x, y, yaw), sent at once."""

    def __init__(self, odom=(0.0, 0.0, 0.0), tracks_type=TrackedObjectArray, tracks_queue=10):
        import tf2_ros
        from geometry_msgs.msg import TransformStamped
        self.map_pub = rospy.Publisher("/gohome/map", LaneletMap, queue_size=1, latch=True)
        self.tracks_pub = rospy.Publisher("/gohome/tracks", tracks_type, queue_size=tracks_queue)
        self.tf = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = "map", "odom"
        t.transform.translation.x, t.transform.translation.y = float(odom[0]), float(odom[1])
        t.transform.rotation.z, t.transform.rotation.w = math.sin(odom[2] / 2), math.cos(odom[2] / 2)
        self.tf.sendTransform(t)


def wait_player_finished(player, timeout=200.0):
    """True once the scenario player `player` (node name) set ~finished, within `timeout` s."""
    deadline = time.time() + timeout
    while time.time() < deadline and not rospy.is_shutdown():
        if rospy.get_param(player + "/finished", False):
            return True
        time.sleep(0.1)
    return bool(rospy.get_param(player + "/finished", False))


def stamp_key(offset, t):
    """The nanosecond stamp scenario_player gives scenario time t (the same computation)."""
    return rospy.Time.from_sec(offset + t).to_nsec()


def predicted_classes(predictor="/network/predictor"):
    """The classes the predictor predicts: its own ~predict_classes (config/predictor.yaml)."""
    return frozenset(rospy.get_param(predictor + "/predict_classes"))


def ids_of_classes(states, classes):
    """Sorted ids of the (track, index) states (gohome_ros_io.states_at) whose class is in classes."""
    return sorted(int(tr.id) for tr, _ in states if tr.cls in classes)


def connect_then_ack(recorders, timeout=60.0):
    """Waits until every Recorder of {ns: Recorder} has a publisher, then advertises its
    acknowledgements on ~ack/<ns>. A lockstep player waits on those, so advertising only once
    connected means no prediction is missed at the start (a slow start of the test under load)."""
    deadline = time.time() + timeout
    while time.time() < deadline and not all(r.sub.get_num_connections() for r in recorders.values()):
        time.sleep(0.05)
    for ns, r in recorders.items():
        if not r.sub.get_num_connections():
            raise AssertionError(f"/{ns}/predictions has no publisher after {timeout:.0f} s (predictor not started?)")
        r.set_ack(f"~ack/{ns}")
