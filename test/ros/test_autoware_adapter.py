#!/usr/bin/env python3
"""rostest: Autoware-layout tracks in (~input_format autoware), Autoware-layout predictions out
(~autoware_predictions_topic) with the same content as the gohome predictions."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import PredictorInputs, Recorder, check_prediction_structure, straight_road_map, wait_connections  # noqa: E402

from gohome.msg import (AutowareObjectClassification, AutowarePredictedObjects, AutowareTrackedObject,  # noqa: E402
                        AutowareTrackedObjects, ObjectClass, PredictionArray)


def autoware_object(uuid, x, y, yaw, speed, label=AutowareObjectClassification.CAR):
    a = AutowareTrackedObject()
    a.object_id = bytes(uuid)
    a.existence_probability = 1.0
    a.classification = [AutowareObjectClassification(label=label, probability=1.0)]
    p = a.kinematics.pose_with_covariance.pose
    p.position.x, p.position.y = x, y
    p.orientation.z, p.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    a.kinematics.twist_with_covariance.twist.linear.x = speed  # object frame: along the heading
    a.shape.dimensions.x, a.shape.dimensions.y, a.shape.dimensions.z = 4.5, 1.8, 1.5
    return a


def id_of(uuid):
    return int.from_bytes(bytes(uuid)[:8], "little", signed=True)


class AutowareAdapter(unittest.TestCase):
    def test_same_content_both_layouts(self):
        K, dt = rospy.get_param("~num_modes"), rospy.get_param("~dt")
        gohome_preds = Recorder("/gohome/predictions", PredictionArray)
        autoware_preds = Recorder("/gohome/autoware/predicted_objects", AutowarePredictedObjects)
        inputs = PredictorInputs(tracks_type=AutowareTrackedObjects)
        tracks_pub = inputs.tracks_pub
        self.assertTrue(wait_connections(tracks_pub), "the predictor never subscribed /gohome/tracks")
        inputs.map_pub.publish(straight_road_map())
        time.sleep(0.5)
        east = list(range(1, 17))           # a car driving east at 10 m/s
        west = list(range(101, 117))        # and one driving west at 5 m/s, in the other lane
        for k in range(10):
            msg = AutowareTrackedObjects()
            msg.header.stamp = rospy.Time.now()
            msg.header.frame_id = "odom"
            msg.objects = [autoware_object(east, 1.0 * k, 0.0, 0.0, 10.0),
                           autoware_object(west, 40 - 0.5 * k, 3.5, math.pi, 5.0)]
            tracks_pub.publish(msg)
            time.sleep(0.1)
        self.assertTrue(gohome_preds.wait_count(5, 15.0), "fewer than 5 gohome predictions")
        self.assertTrue(autoware_preds.wait_count(5, 15.0), "fewer than 5 Autoware predictions")
        time.sleep(0.3)
        with gohome_preds.lock, autoware_preds.lock:
            by_stamp = {m.header.stamp: m for m in gohome_preds.msgs}
            pairs = [(by_stamp[a.header.stamp], a) for a in autoware_preds.msgs if a.header.stamp in by_stamp]
        self.assertGreaterEqual(len(pairs), 5)
        for g, a in pairs:
            check_prediction_structure(self, g, K, dt, "map")
            self.assertEqual(a.header.frame_id, "map")
            self.assertEqual(sorted(o.id for o in g.objects), sorted([id_of(east), id_of(west)]))
            self.assertEqual(len(a.objects), len(g.objects))
            for go, ao in zip(g.objects, a.objects):
                self.assertEqual(id_of(ao.object_id), go.id)
                self.assertEqual(bytes(ao.object_id), bytes(east if go.id == id_of(east) else west))
                self.assertEqual(go.classification.value, ObjectClass.VEHICLE)
                self.assertEqual([c.label for c in ao.classification], [AutowareObjectClassification.CAR])
                speed = 10.0 if go.id == id_of(east) else 5.0
                twist = ao.kinematics.initial_twist_with_covariance.twist.linear
                self.assertAlmostEqual(twist.x, speed, places=6)  # back in the object frame
                self.assertAlmostEqual(twist.y, 0.0, places=6)
                paths = ao.kinematics.predicted_paths
                self.assertEqual(len(paths), len(go.trajectories))
                for path, traj in zip(paths, go.trajectories):
                    self.assertAlmostEqual(path.confidence, traj.probability, places=6)
                    self.assertAlmostEqual(path.time_step.to_sec(), dt, places=9)
                    self.assertEqual([(p.position.x, p.position.y) for p in path.path],
                                     [(p.pose.position.x, p.pose.position.y) for p in traj.poses])
            # The car driving west is predicted going west: its velocity was turned into the map frame.
            w = [o for o in g.objects if o.id == id_of(west)][0]
            self.assertLess(w.trajectories[0].poses[-1].pose.position.x, w.trajectories[0].poses[0].pose.position.x)


if __name__ == "__main__":
    rospy.init_node("test_autoware_adapter")
    rostest.rosrun("gohome", "autoware_adapter", AutowareAdapter)
