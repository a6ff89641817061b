#!/usr/bin/env python3
"""rostest: the predictor's /diagnostics status follows its state, with the cause in the message."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import PredictorInputs, obj, straight_road_map, tracks, wait_connections  # noqa: E402

LEVELS = {DiagnosticStatus.OK: "OK", DiagnosticStatus.WARN: "WARN", DiagnosticStatus.ERROR: "ERROR"}


class Diagnostics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.statuses = []
        self.sub = rospy.Subscriber("/diagnostics", DiagnosticArray, self._cb, queue_size=50)
        self.inputs = PredictorInputs()
        self.x = 0.0
        self.bad = False
        self.sending = False
        self.assertTrue(wait_connections(self.inputs.tracks_pub), "the predictor never subscribed /tracks")

    def _cb(self, msg):
        with self.lock:
            self.statuses += [s for s in msg.status if s.name.endswith("predictor")]

    def wait_status(self, level, text, timeout=15.0):
        """The first status after now with `level` whose message contains `text`."""
        with self.lock:
            start = len(self.statuses)
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            with self.lock:
                for s in self.statuses[start:]:
                    if s.level == level and text in s.message:
                        return s
            time.sleep(0.05)
        with self.lock:
            seen = [(LEVELS.get(s.level, s.level), s.message) for s in self.statuses[start:]]
        self.fail(f"no {LEVELS[level]} status containing {text!r} within {timeout} s; saw {seen[-5:]}")

    def _send_loop(self):
        while self.sending and not rospy.is_shutdown():
            self.x += 1.0
            objs = [obj(1, self.x, 0.0), obj(3, self.x - 8, 3.5)]
            if self.bad:
                nan = obj(2, self.x, 0.0)
                nan.pose.position.x = float("nan")
                objs.append(nan)
            self.inputs.tracks_pub.publish(tracks(rospy.Time.now(), "odom", objs))
            time.sleep(0.1)

    def test_status_follows_the_state(self):
        s = self.wait_status(DiagnosticStatus.ERROR, "no map received")
        values = {kv.key: kv.value for kv in s.values}
        self.assertEqual(values["map"], "(none)")
        self.assertEqual(len(values["model config hash"]), 16)
        self.assertTrue(values["model file"].endswith(".safetensors"), values["model file"])

        self.inputs.map_pub.publish(straight_road_map(source="diagnostics road"))
        self.wait_status(DiagnosticStatus.WARN, "no tracks on")
        self.sending = True
        sender = threading.Thread(target=self._send_loop, daemon=True)
        sender.start()
        try:
            s = self.wait_status(DiagnosticStatus.OK, "predicting")
            values = {kv.key: kv.value for kv in s.values}
            self.assertEqual(values["map"], "diagnostics road")
            self.assertEqual(values["map lanelets"], "2")
            self.assertGreater(float(values["tracks rate [Hz]"]), 3.0)
            self.assertGreater(float(values["latency p50 [ms]"]), 0.0)

            self.bad = True
            s = self.wait_status(DiagnosticStatus.WARN, "inputs rejected in the last period: non-finite value")
            values = {kv.key: kv.value for kv in s.values}
            self.assertGreater(int(values["rejected (total): non-finite value"]), 0)
            self.bad = False
            self.wait_status(DiagnosticStatus.OK, "predicting")

            empty = straight_road_map(source="diagnostics empty", lanes=0)
            self.inputs.map_pub.publish(empty)
            self.wait_status(DiagnosticStatus.ERROR, "has no usable lanelet")
            self.inputs.map_pub.publish(straight_road_map(source="diagnostics road again"))
            self.wait_status(DiagnosticStatus.OK, "predicting")
        finally:
            self.sending = False
            sender.join(2.0)
        self.wait_status(DiagnosticStatus.WARN, "no tracks on")


if __name__ == "__main__":
    rospy.init_node("test_diagnostics")
    rostest.rosrun("gohome", "diagnostics", Diagnostics)
