#!/usr/bin/env python3
"""rostest: the nodelet and the standalone node start, publish, and agree on the same input."""
import os
import sys
import time
import unittest

import rospy
import rostest
from std_msgs.msg import Float64
from visualization_msgs.msg import Marker, MarkerArray

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import (PredictorInputs, Recorder, check_prediction_structure, obj, straight_road_map,  # noqa: E402
                          tracks, wait_connections)

from gohome.msg import PredictionArray  # noqa: E402


class ArrivalRecorder(Recorder):
    """A Float64 topic's values with the wall time each arrived here: msgs holds (time, value)."""

    def __init__(self, topic):
        super().__init__(topic, Float64)

    def _cb(self, m):
        with self.lock:
            self.msgs.append((time.time(), m.data))


class NodeletAndNode(unittest.TestCase):
    def test_both_publish_the_same(self):
        K, dt = rospy.get_param("~num_modes"), rospy.get_param("~dt")
        rec = {ns: Recorder(f"/{ns}/gohome/predictions", PredictionArray) for ns in ("nodelet", "node")}
        markers = Recorder("/nodelet/gohome/predictions/markers", MarkerArray)
        ms = Recorder("/node/gohome/predictions/processing_time", Float64)
        latency = ArrivalRecorder("/node/gohome/predictions/latency")
        inputs = PredictorInputs((3.0, 0.0, 0.0))
        map_pub, tracks_pub = inputs.map_pub, inputs.tracks_pub
        self.assertTrue(wait_connections(tracks_pub, 2), "both predictors should subscribe /tracks")
        for sub in (rec["node"].sub, ms.sub, latency.sub):  # every cycle's three messages kept
            end = time.time() + 10
            while sub.get_num_connections() == 0 and time.time() < end:
                time.sleep(0.05)
        map_pub.publish(straight_road_map())
        time.sleep(1.0)
        stamps, sent_at = [], {}
        for k in range(5):
            stamp = rospy.Time.now()
            stamps.append(stamp)
            sent_at[stamp] = time.time()
            tracks_pub.publish(tracks(stamp, "odom", [obj(1, k * 1.0, 0.0), obj(3, k * 1.0 - 8, 3.5)]))
            time.sleep(0.2)
        for stamp in stamps:
            a = rec["nodelet"].wait_stamp(stamp)
            b = rec["node"].wait_stamp(stamp)
            self.assertIsNotNone(a, "the nodelet published nothing")
            self.assertIsNotNone(b, "predictor_node published nothing")
            check_prediction_structure(self, a, K, dt, "map")
            self.assertEqual([o.id for o in a.objects], [1, 3])
            for oa, ob in zip(a.objects, b.objects):  # same class, same input: same numbers
                self.assertEqual(oa.id, ob.id)
                self.assertEqual(oa.fallback, ob.fallback)
                for ta, tb in zip(oa.trajectories, ob.trajectories):
                    self.assertAlmostEqual(ta.probability, tb.probability, places=9)
                    for pa, pb in zip(ta.poses, tb.poses):
                        self.assertAlmostEqual(pa.pose.position.x, pb.pose.position.x, places=6)
                        self.assertAlmostEqual(pa.pose.position.y, pb.pose.position.y, places=6)
        self.assertTrue(markers.wait_count(1), "no markers")
        m = markers.msgs[-1]
        self.assertEqual(m.markers[0].action, Marker.DELETEALL)
        self.assertEqual(len(m.markers), 1 + 2 * K)  # DELETEALL + one strip per trajectory
        self.assertTrue(ms.wait_count(1), "no processing time")
        self.assertGreater(ms.msgs[-1].data, 0.0)
        # Each cycle publishes its predictions, then its processing time and latency. The latency
        # (tracks message received to predictions published) holds the cycle's processing, and is
        # at most the time from this test sending the tracks to it receiving the latency.
        n = len(rec["node"].msgs)
        self.assertTrue(latency.wait_count(n) and ms.wait_count(n), "a cycle without its times")
        self.assertEqual((len(ms.msgs), len(latency.msgs)), (n, n))
        for pred, processing, (arrived, lat) in zip(rec["node"].msgs, ms.msgs, latency.msgs):
            self.assertIn(pred.header.stamp, sent_at)
            self.assertGreaterEqual(lat, processing.data)
            self.assertLessEqual(lat, (arrived - sent_at[pred.header.stamp]) * 1e3)


if __name__ == "__main__":
    rospy.init_node("test_nodelet_and_node")
    rostest.rosrun("gohome", "nodelet_and_node", NodeletAndNode)
