#!/usr/bin/env python3
"""rostest: tracks messages that come faster than predictions all reach the track histories.

The same 30 messages (20 accelerating cars) are sent twice: once as a burst, 5 ms apart, far
faster than one prediction of 20 targets, and once in lockstep, each sent only after the
prediction of the one before arrived, 100 s later (so that the first run's tracks are gone). In
lockstep no message can be lost, so the predictions of the last message of both runs must be
equal. A predictor that loses messages while it predicts has holes in its histories in the
burst run, and predicts something else."""
import os
import sys
import time
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import PredictorInputs, Recorder, obj, straight_road_map, tracks, wait_connections  # noqa: E402

from gohome.msg import PredictionArray  # noqa: E402

STEPS, CARS, DT = 30, 20, 0.1


def cars(k):
    """The cars at step k: on two lanes, each with its own speed and acceleration."""
    t = k * DT
    out = []
    for i in range(CARS):
        v0, a = 6.0 + 0.5 * i, (-1.0) ** i * 1.5
        x = -70.0 + 7.0 * (i // 2) + v0 * t + 0.5 * a * t * t
        out.append(obj(i + 1, x, 3.5 * (i % 2), v=v0 + a * t))
    return out


class Burst(unittest.TestCase):
    def test_every_message_reaches_the_histories(self):
        rec = Recorder("/gohome/predictions", PredictionArray)
        inputs = PredictorInputs(tracks_queue=100)  # the publisher drops none of the burst
        self.assertTrue(wait_connections(inputs.tracks_pub), "the predictor should subscribe /gohome/tracks")
        inputs.map_pub.publish(straight_road_map(length=400.0))
        time.sleep(1.0)
        now = rospy.Time.now()
        burst = [now + rospy.Duration(k * DT) for k in range(STEPS)]
        for k, stamp in enumerate(burst):
            inputs.tracks_pub.publish(tracks(stamp, "odom", cars(k)))
            time.sleep(0.005)
        last_burst = rec.wait_stamp(burst[-1], timeout=30.0)
        self.assertIsNotNone(last_burst, "no prediction of the burst's last message")
        answered = sum(1 for s in burst if rec.with_stamp(s))
        self.assertLess(answered, STEPS, "every burst message got its own prediction: either the "
                        "predictor kept up (nothing was tested) or it predicted old messages one by "
                        "one instead of the newest")

        lockstep = [now + rospy.Duration(100.0 + k * DT) for k in range(STEPS)]
        for k, stamp in enumerate(lockstep):
            inputs.tracks_pub.publish(tracks(stamp, "odom", cars(k)))
            self.assertIsNotNone(rec.wait_stamp(stamp, timeout=30.0), f"no prediction of lockstep step {k}")
        last_lockstep = rec.with_stamp(lockstep[-1])[0]

        self.assertEqual([o.id for o in last_burst.objects], [o.id for o in last_lockstep.objects])
        self.assertEqual(len(last_burst.objects), CARS)
        for a, b in zip(last_burst.objects, last_lockstep.objects):
            self.assertEqual(a.fallback, b.fallback, f"object {a.id}")
            for ta, tb in zip(a.trajectories, b.trajectories):
                self.assertAlmostEqual(ta.probability, tb.probability, places=6, msg=f"object {a.id}")
                for pa, pb in zip(ta.poses, tb.poses):
                    self.assertAlmostEqual(pa.pose.position.x, pb.pose.position.x, places=4, msg=f"object {a.id}")
                    self.assertAlmostEqual(pa.pose.position.y, pb.pose.position.y, places=4, msg=f"object {a.id}")


if __name__ == "__main__":
    rospy.init_node("test_burst")
    rostest.rosrun("gohome", "burst", Burst)
