#!/usr/bin/env python3
"""rostest: timer mode (predict_rate > 0). The test owns /clock (sim time) and sends tracks at
10 Hz of sim time, 2.5 times faster than real time; the predictor's 2 Hz timer runs on sim time.

Per step the test sends the tracks message, waits until the predictor processed it (a marker
object with a NaN position makes the predictor log one line per processed message:
warn_throttle 0), and only then moves /clock to the message's stamp; so when the timer fires,
the latest tracks message is the one of the current clock. Checked:
- count: one prediction per 0.5 s of sim time (7 or 8 over the 3.9 s stream), not one per
  message (39) nor one per 0.5 s of wall time (about 3);
- latest tracks: consecutive stamps 5 messages apart (one message of slack for a timer
  callback that runs late), each stamp a sent message's, with that message's objects, and the
  first predicted point where that message's object will be 0.1 s later (physics fallback);
- no prediction without new tracks: the clock runs on 1.5 s (3 ticks) after the last message;
  no message is predicted twice, so only the last one may still be predicted, once. (A final
  message, predicted at the next tick, marks the end: everything before it has arrived.)
"""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Clock

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from rostest_util import (PredictorInputs, LogCounter, Recorder, RosoutCollector, obj, straight_road_map,  # noqa: E402
                          tracks)

from gohome.msg import PredictionArray  # noqa: E402

T_START = 100.0   # sim s of the first tracks message
STEPS = 40        # tracks messages: 3.9 s of sim time
MARKER = 99       # the NaN object: one log line per processed message
V = 10.0          # m/s along +x
Y = {1: 0.2, 3: 3.7}   # lateral positions, 0.2 m off the lane centrelines (0 m would not be the fallback)


def x_of(oid, t):
    return V * (t - T_START) - (20.0 if oid == 1 else 30.0)


class PredictRate(unittest.TestCase):
    def setUp(self):
        self.rate = rospy.get_param("~predict_rate")
        self.dt_tracks = 1.0 / rospy.get_param("~tracks_rate")
        self.speedup = rospy.get_param("~speedup")
        self.log = RosoutCollector()
        self.processed = LogCounter(f"object {MARKER} has a non-finite position")
        self.preds = Recorder("/gohome/predictions", PredictionArray)
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.inputs = PredictorInputs()
        self.map_pub, self.tracks_pub = self.inputs.map_pub, self.inputs.tracks_pub

    def clock(self, t):
        self.clock_pub.publish(Clock(clock=rospy.Time.from_sec(t)))

    def objects_at(self, k):
        t = T_START + k * self.dt_tracks
        objs = [obj(1, x_of(1, t), Y[1], v=V)]
        if k >= 10:   # object 3 joins later: the object set tells the messages apart too
            objs.append(obj(3, x_of(3, t), Y[3], v=V))
        marker = obj(MARKER, 0.0, 0.0)
        marker.pose.position.x = float("nan")
        return objs + [marker]

    def test_timer_mode(self):
        # The clock stands just before the stream (off the 0.1 s grid) until the predictor has
        # the map; its timer then runs from there.
        t0 = T_START - 0.03
        end = time.time() + 20
        while self.tracks_pub.get_num_connections() < 1 and time.time() < end:
            self.clock(t0)
            time.sleep(0.05)
        self.assertGreater(self.tracks_pub.get_num_connections(), 0, "the predictor never subscribed /tracks")
        self.map_pub.publish(straight_road_map())
        for _ in range(100):   # keep the clock coming while the map is being set
            self.clock(t0)
            if self.log.wait_for("lanelets in frame map", 0.1):
                break
        self.assertTrue(self.log.matching("lanelets in frame map"), "the predictor never took the map")

        sent = {}
        wall_start = time.time()
        for k in range(STEPS):
            stamp = rospy.Time.from_sec(T_START + k * self.dt_tracks)
            msg = tracks(stamp, "odom", self.objects_at(k))
            sent[stamp.to_nsec()] = (k, sorted(o.id for o in msg.objects if o.id != MARKER))
            self.tracks_pub.publish(msg)
            self.assertTrue(self.processed.wait_count(k + 1, 10.0),
                            f"the predictor did not process tracks message {k} within 10 s")
            self.clock(stamp.to_sec())
            time.sleep(self.dt_tracks / self.speedup)   # the stream's pace (faster than real time)
        wall = time.time() - wall_start
        with self.preds.lock:
            n_stream = len(self.preds.msgs)   # for the report only: deliveries may lag
        last = T_START + (STEPS - 1) * self.dt_tracks
        for i in range(1, 31):   # 1.5 s of sim time without tracks
            self.clock(last + i * 0.05)
            time.sleep(0.05 / self.speedup)
        # A last message (object 7 only), clock on until it is predicted: predictions come in
        # order on one connection, so every earlier one has arrived by then.
        flush = rospy.Time.from_sec(last + 1.55)
        self.tracks_pub.publish(tracks(flush, "odom", [obj(7, 0.0, 0.2, v=V)]))
        t = flush.to_sec()
        while self.preds.wait_stamp(flush, 0.05 / self.speedup) is None and t < flush.to_sec() + 2.0:
            t += 0.05
            self.clock(t)
        self.assertIsNotNone(self.preds.wait_stamp(flush, 5.0), "the last message was never predicted")
        with self.preds.lock:
            msgs = [m for m in self.preds.msgs if m.header.stamp != flush]

        stamps = [m.header.stamp.to_sec() for m in msgs]
        print(f"timer mode: {STEPS} tracks messages over {last - T_START:.1f} s sim ({wall:.2f} s wall), "
              f"{n_stream} predictions during the stream, {len(msgs)} in all, at t-{T_START:.0f} = "
              f"{[round(s - T_START, 2) for s in stamps]}")
        self.assertEqual(len(set(stamps)), len(stamps), "a tracks message was predicted twice "
                         "(the timer predicted again without new tracks)")
        steps = []
        for m in msgs:
            key = m.header.stamp.to_nsec()
            self.assertIn(key, sent, f"prediction stamp {m.header.stamp.to_sec()} is no tracks message's")
            k, ids = sent[key]
            steps.append(k)
            self.assertEqual(sorted(o.id for o in m.objects), ids, f"objects of the prediction of message {k}")
            t = m.header.stamp.to_sec()
            for o in m.objects:
                self.assertTrue(o.fallback, f"object {o.id}: not on the physics fallback")
                p = o.trajectories[0].poses[0].pose.position
                err = math.hypot(p.x - x_of(o.id, t + 0.1), p.y - Y[o.id])
                self.assertLess(err, 0.3, f"message {k} object {o.id}: first point {err:.2f} m off "
                                          f"where that message's object is 0.1 s later")
        self.assertEqual(steps, sorted(steps), "predictions out of order")
        # The last message may also be predicted by the first tick after the stream.
        core = steps[:-1] if steps and steps[-1] == STEPS - 1 else steps
        per = round(1.0 / (self.rate * self.dt_tracks))   # 5 messages per prediction
        gaps = [b - a for a, b in zip(core, core[1:])]
        print(f"timer mode: predicted messages {steps}, gaps {gaps} (expected {per})")
        span = last - T_START
        self.assertGreaterEqual(len(core), math.floor(span * self.rate) - 1,
                                f"too few predictions for {self.rate} Hz of sim time: {steps}")
        self.assertLessEqual(len(core), math.ceil(span * self.rate),
                             f"too many predictions for {self.rate} Hz of sim time: {steps}")
        for g in gaps:
            self.assertIn(g, (per - 1, per, per + 1), f"predicted messages {steps}: not every {per}th")
        self.assertAlmostEqual((core[-1] - core[0]) / len(gaps), per, delta=0.5)

if __name__ == "__main__":
    rospy.init_node("test_predict_rate")
    rostest.rosrun("gohome", "predict_rate", PredictRate)
