#!/usr/bin/env python3
"""rostest: scripts/lcm_example_subscriber.py, run as its own process (--count N --timeout S),
prints what the predictor publishes: per ROS message (matched by seq) the stamp, frame and
number of objects, and per object its id, class, number of modes, network/fallback (with the
reason) and the most likely mode's end point and probability; it exits 0 after N messages."""
import os
import re
import subprocess
import sys
import threading
import unittest

import rospy
import rostest

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, HERE)
from rostest_util import class_name, PredictorInputs, Recorder, RosoutCollector, obj, straight_road_map, tracks, wait_connections  # noqa: E402

from gohome.msg import PredictionArray  # noqa: E402

SUBSCRIBER = os.path.join(HERE, "..", "..", "scripts", "lcm_example_subscriber.py")
N = 6
HEAD = re.compile(r"^(\S+) seq (\d+) t=(\d+\.\d{3}) frame (\S+): (\d+) objects$")
OBJ = re.compile(r"^  object (-?\d+) (\S+): (\d+) modes, (network|fallback \((.*)\)), "
                 r"best (?:ends at \((-?\d+\.\d), (-?\d+\.\d)\) p=(\d\.\d\d)|-)$")


class LcmSubscriber(unittest.TestCase):
    def test_example_subscriber_prints_the_predictions(self):
        url, channel = rospy.get_param("~lcm_url"), rospy.get_param("~lcm_channel")
        proc = subprocess.Popen([sys.executable, SUBSCRIBER, "--url", url, "--channel", channel,
                                 "--count", str(N), "--timeout", "30"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        err_lines = []
        listening = threading.Event()

        def read_stderr():
            for line in proc.stderr:
                err_lines.append(line)
                if line.startswith("listening on"):
                    listening.set()
        threading.Thread(target=read_stderr, daemon=True).start()
        try:
            self.assertTrue(listening.wait(20.0), f"the subscriber never said it listens: {err_lines}")
            log = RosoutCollector()
            preds = Recorder("/gohome/predictions", PredictionArray)
            inputs = PredictorInputs()
            map_pub, tracks_pub = inputs.map_pub, inputs.tracks_pub
            self.assertTrue(wait_connections(tracks_pub), "the predictor never subscribed /tracks")
            map_pub.publish(straight_road_map(source="lcm subscriber road"))
            self.assertTrue(log.wait_for("map 'lcm subscriber road'", 10.0), "the predictor never took the map")
            ros = []
            for k in range(N):
                # 1 and 3 on the road (network), 5 far off it (fallback: "far from any lane")
                objs = [obj(1, k * 1.0, 0.0), obj(3, k * 1.0 - 8, 3.5), obj(5, 10.0, 40.0, v=3.0)]
                stamp = rospy.Time.now()
                tracks_pub.publish(tracks(stamp, "odom", objs))
                m = preds.wait_stamp(stamp, 10.0)
                self.assertIsNotNone(m, f"no ROS prediction of tracks message {k}")
                ros.append(m)
            out, _ = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        self.assertEqual(proc.returncode, 0, f"subscriber exit status {proc.returncode}: {''.join(err_lines)}")

        printed, current = {}, None
        for line in out.splitlines():
            h = HEAD.match(line)
            if h:
                current = {"channel": h[1], "t": float(h[3]), "frame": h[4], "n": int(h[5]), "objects": []}
                printed[int(h[2])] = current
                continue
            o = OBJ.match(line)
            self.assertIsNotNone(o, f"unexpected subscriber line {line!r}")
            self.assertIsNotNone(current, f"object line before any message line: {line!r}")
            current["objects"].append(o)
        self.assertEqual(len(printed), N, f"the subscriber printed {len(printed)} messages:\n{out}")
        fallbacks = 0
        for m in ros:
            p = printed.get(m.header.seq)
            self.assertIsNotNone(p, f"ROS message seq {m.header.seq} not printed; printed {sorted(printed)}")
            self.assertEqual(p["channel"], "GOHOME_PREDICTIONS")
            self.assertAlmostEqual(p["t"], m.header.stamp.to_sec(), delta=6e-4)
            self.assertEqual(p["frame"], m.header.frame_id)
            self.assertEqual(p["n"], len(m.objects))
            self.assertEqual([int(o[1]) for o in p["objects"]], [o.id for o in m.objects])
            for po, ro in zip(p["objects"], m.objects):
                what = f"seq {m.header.seq} object {ro.id}"
                self.assertEqual(po[2], class_name(ro.classification.value), what)
                self.assertEqual(int(po[3]), len(ro.trajectories), what)
                self.assertEqual(po[4].startswith("fallback"), ro.fallback, what)
                if ro.fallback:
                    fallbacks += 1
                    self.assertEqual(po[5], ro.fallback_reason, what)
                best = ro.trajectories[0]
                end = best.poses[-1].pose.position
                self.assertLessEqual(abs(float(po[6]) - end.x), 0.051, what)
                self.assertLessEqual(abs(float(po[7]) - end.y), 0.051, what)
                self.assertLessEqual(abs(float(po[8]) - best.probability), 0.0051, what)
        self.assertGreater(fallbacks, 0, "no fallback object was printed (object 5 is off the road)")
        print(f"lcm_example_subscriber: {len(printed)} messages, "
              f"{sum(len(p['objects']) for p in printed.values())} objects printed, all as on ROS")


if __name__ == "__main__":
    rospy.init_node("test_lcm_subscriber")
    rostest.rosrun("gohome", "lcm_subscriber", LcmSubscriber)
