#!/usr/bin/env python3
"""rostest: the predictor survives bad input, says why once per cause, never predicts wrongly."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import (PredictorInputs, Recorder, RosoutCollector, check_prediction_structure, obj,  # noqa: E402
                          straight_road_map, tracks, wait_connections)

from gohome.msg import LaneletMap, PredictionArray  # noqa: E402

# odom in map: translated and rotated, so an untransformed object would sit off the road.
ODOM_X, ODOM_Y, ODOM_YAW = 40.0, -25.0, 0.6


def to_odom(o):
    """An object given in map coordinates, re-expressed in odom (what a tracker would send)."""
    c, s = math.cos(ODOM_YAW), math.sin(ODOM_YAW)
    dx, dy = o.pose.position.x - ODOM_X, o.pose.position.y - ODOM_Y
    o.pose.position.x, o.pose.position.y = c * dx + s * dy, -s * dx + c * dy
    yaw = 2 * math.atan2(o.pose.orientation.z, o.pose.orientation.w) - ODOM_YAW
    o.pose.orientation.z, o.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    vx, vy = o.twist.linear.x, o.twist.linear.y
    o.twist.linear.x, o.twist.linear.y = c * vx + s * vy, -s * vx + c * vy
    return o


class BadInput(unittest.TestCase):
    def setUp(self):
        self.K = rospy.get_param("~num_modes")
        self.dt = rospy.get_param("~dt")
        self.log = RosoutCollector()
        self.preds = Recorder("/gohome/predictions", PredictionArray)
        self.inputs = PredictorInputs((ODOM_X, ODOM_Y, ODOM_YAW))
        self.map_pub, self.tracks_pub = self.inputs.map_pub, self.inputs.tracks_pub
        self.x = 0.0
        self.assertTrue(wait_connections(self.tracks_pub), "the predictor never subscribed /tracks")

    def send(self, extra=(), frame="odom", stamp=None, good=True):
        """Objects 1 (lane y=0) and 3 (lane y=3.5) driving +x at 10 m/s, plus `extra`."""
        self.x += 1.0
        objs = [obj(1, self.x, 0.0), obj(3, self.x - 8, 3.5)] if good else []
        objs += list(extra)
        stamp = stamp or rospy.Time.now()
        self.tracks_pub.publish(tracks(stamp, frame, [to_odom(o) for o in objs]))
        return stamp

    def expect_prediction(self, stamp, ids, what):
        msg = self.preds.wait_stamp(stamp, timeout=10.0)
        self.assertIsNotNone(msg, f"{what}: no predictions for the message at {stamp.to_sec()}")
        self.assertEqual(sorted(o.id for o in msg.objects), sorted(ids), what)
        check_prediction_structure(self, msg, self.K, self.dt, "map")
        return msg

    def expect_log(self, text):
        self.assertTrue(self.log.wait_for(text, 10.0), f"no log line containing {text!r}")

    def test_bad_input_sequence(self):
        self.map_pub.publish(straight_road_map(source="test straight road"))
        self.expect_log("map 'test straight road'")
        for _ in range(3):
            msg = self.expect_prediction(self.send(), [1, 3], "plain input")
            time.sleep(0.1)
        # Object 1 at (x, 0) in map: the published trajectories start next to it, in the map frame
        # (had the odom transform been skipped, they would start ~47 m away).
        o1 = [o for o in msg.objects if o.id == 1][0]
        first = o1.trajectories[0].poses[0].pose.position
        self.assertLess(math.hypot(first.x - self.x, first.y), 25.0)

        nan = obj(2, self.x, 0.0)
        nan.pose.position.x = float("nan")
        self.expect_prediction(self.send([nan]), [1, 3], "NaN pose of object 2")
        self.expect_log("object 2 has a non-finite position")

        self.expect_prediction(self.send([obj(4, self.x, 3.5, cls=42)]), [1, 3],
                               "unknown class of object 4")
        self.expect_log("object 4 has class value 42, not a gohome/ObjectClass constant")

        far = obj(5, self.x, 0.0)
        far.pose.position.y = 1e30
        self.expect_prediction(self.send([far]), [1, 3], "absurd coordinate of object 5")
        self.expect_log("object 5: value beyond the input bounds (")

        twice = [obj(6, self.x + 20, 0.0), obj(6, self.x + 40, 0.0)]
        msg = self.expect_prediction(self.send(twice), [1, 3], "object 6 twice in one message")
        self.expect_log("object 6 appears 2 times in one message")

        late = msg.header.stamp - rospy.Duration(0.3)
        self.send(stamp=late)
        self.expect_log("late transform?): dropped")
        time.sleep(0.3)
        self.assertEqual(self.preds.with_stamp(late), [], "predicted a late message")

        # Each waits for its transform (tf_timeout 0.1 s, tf_queue_size 2), then is dropped.
        stamps = [self.send(frame="lidar_without_tf") for _ in range(3)]
        self.expect_log("no transform map <- lidar_without_tf")
        time.sleep(0.5)
        for stamp in stamps:
            self.assertEqual(self.preds.with_stamp(stamp), [], "predicted a message without TF")
        self.expect_prediction(self.send(), [1, 3], "after a missing TF")

        empty = LaneletMap()
        empty.header.frame_id = "map"
        empty.source = "test empty map"
        self.map_pub.publish(empty)
        self.expect_log("no usable lanelets")
        self.expect_log("map replaced: 'test empty map'")
        msg = self.expect_prediction(self.send(), [1, 3], "empty map")
        for o in msg.objects:
            self.assertTrue(o.fallback, f"object {o.id} predicted by the network without a map")

        self.map_pub.publish(straight_road_map(source="test road again"))
        self.expect_log("map replaced: 'test road again'")
        time.sleep(0.2)
        msg = self.expect_prediction(self.send(), [1, 3], "map replaced")
        o1 = [o for o in msg.objects if o.id == 1][0]
        self.assertFalse(o1.fallback, f"object 1 on the replaced map fell back: {o1.fallback_reason}")

        last = msg.header.stamp
        back = last - rospy.Duration(5.0)
        self.expect_prediction(self.send(stamp=back), [1, 3], "time going backwards")
        self.expect_log("time went backwards")

        self.expect_prediction(self.send(), [1, 3], "after all of it")


if __name__ == "__main__":
    rospy.init_node("test_bad_input")
    rostest.rosrun("gohome", "bad_input", BadInput)
