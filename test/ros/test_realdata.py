#!/usr/bin/env python3
"""rostest: the bundled model on real recorded data (INTERACTION DR_USA_Intersection_EP0,
validation time range), checked against the recording's own ground truth and against a
constant-velocity baseline computed here from that ground truth (realdata.test).

The data is licensed and never in the repository: it is read where it lies ($GOHOME_DATA, else
../shared/data beside the source, as training/gohome_training/datasets/splits.py data_root();
cmake/ros_tests.cmake resolves it when it configures). Without it every test skips with
"SKIPPED: real data not found at <path> ..." (and the launch starts no other node).

The player plays the slice ~t_start .. ~t_end of the recording in lockstep with this test's
acknowledgements (~ack/network: the stamp of each prediction recorded here), so every tracks
message is predicted and each prediction depends on the recording alone, not on the load.

- lockstep: every step of the slice played and predicted, none timed out;
- every prediction well formed (rostest_util.check_prediction_structure), and at every step
  exactly the vehicles present in the recording are predicted;
- accuracy over the predictions with a full 1 s history inside the played slice and the full
  3 s ground-truth future in the recording: the network's mean minADE / minFDE over its K modes
  under fixed bounds, and under the constant-velocity baseline's ADE / FDE on the same
  predictions (speed |v| along the yaw, as training/gohome_training/baselines.py).
"""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))
import gohome_ros_io as io  # noqa: E402
from rostest_util import (Recorder, check_prediction_structure, connect_then_ack,  # noqa: E402
                          ids_of_classes, model_config, predicted_classes, stamp_key,
                          wait_player_finished)

from gohome.msg import PredictionArray  # noqa: E402

PLAYER = "/scenario_player"
# Bounds of the network (mean minADE / minFDE over K = 6 modes, 3 s horizon) on the slice
# 144 .. 164 s, about 1.5x the values of the model bundled now (stage 2 with wide lanelets split,
# models/runs/interaction10_sublanes after its 40 epochs, 2026-12-25): minADE 0.160 m, minFDE
# 0.371 m over n = 959 predictions (lockstep: the same on every run). Its epoch 20, bundled
# before, measured 0.163 / 0.386 m, the stage-1 lane-frame model 0.166 / 0.387 m, the
# target-frame model 0.176 / 0.456 m, its first stage's end 0.187 / 0.498 m, the EP0-only model
# 0.460 / 1.001 m; constant velocity on the same predictions: ADE 1.406 m, FDE 3.811 m. A worse
# model fails here and must be reviewed (then measure again and move the bounds). For comparison,
# docs/results.md on the whole EP0 validation range (one window every 10 steps, n = 148): minADE
# 0.18 m, minFDE 0.44 m; constant velocity FDE 3.7 m.
NETWORK_MEAN_MIN_ADE = 0.25
NETWORK_MEAN_MIN_FDE = 0.58
MIN_PREDICTIONS = 800      # with a full history and future; measured 959
MIN_NETWORK_SHARE = 0.9    # of those, predicted by the network (not the fallback); measured 1.0


class RealData(unittest.TestCase):
    skip_reason = None

    @classmethod
    def setUpClass(cls):
        data = rospy.get_param("~data")
        cls.tracks_file = rospy.get_param("~tracks_file")
        cls.map_file = rospy.get_param("~map_file")
        missing = [f for f in (cls.tracks_file, cls.map_file) if not os.path.isfile(f)]
        if not rospy.get_param("~data_found", True):
            cls.skip_reason = (f"SKIPPED: real data not found at {data} when cmake configured"
                               + (" (it is there now: re-run cmake in the build folder)" if not missing else
                                  ": set GOHOME_DATA or place the data at ../shared/data beside the "
                                  "repository, then re-run cmake"))
        elif missing:
            cls.skip_reason = (f"SKIPPED: real data not found at {data} (missing "
                               f"{', '.join(os.path.relpath(m, data) for m in missing)})")
        if cls.skip_reason:
            print(cls.skip_reason)
            rospy.logwarn(cls.skip_reason)
            return

        t_wall = time.time()
        cls.offset = float(rospy.get_param("~time_offset"))
        cls.t_start = float(rospy.get_param("~t_start"))
        cls.t_end = float(rospy.get_param("~t_end"))
        weights = rospy.get_param("~network_weights")
        if not os.path.exists(weights):
            raise AssertionError(f"bundled weights {weights} missing")
        cls.cfg = model_config(weights)
        cls.classes = predicted_classes("/network/predictor")
        cls.scenario, _ = io.load_scenario(cls.tracks_file)
        cls.dt = float(cls.scenario.dt)
        # The steps the player plays (its own rule for ~t_start / ~t_end).
        cls.times = [t for t in io.timestamps(cls.scenario) if cls.t_start - 1e-6 <= t <= cls.t_end + 1e-6]
        cls.key_to_t = {stamp_key(cls.offset, t): t for t in cls.times}
        # Ground truth of the whole recording, map frame: (track id, step) -> (xy, yaw, speed).
        cls.gt = {}
        for tr in cls.scenario.tracks:
            for i in np.flatnonzero(tr.valid):
                cls.gt[(int(tr.id), cls.step(tr.t[i]))] = (tr.xy[i].astype(float), float(tr.yaw[i]),
                                                          float(np.linalg.norm(tr.vxy[i])))
        cls.rec = Recorder("/network/gohome/predictions", PredictionArray)
        connect_then_ack({"network": cls.rec})   # the player waits on our acknowledgements
        cls.finished = wait_player_finished(PLAYER, 200.0)
        end = time.time() + 20   # our subscription may lag the player's by a few messages
        while time.time() < end and len(cls.scenario_msgs()) < len(cls.times):
            time.sleep(0.05)
        cls.by_stamp = {}
        for m in cls.scenario_msgs():
            k = m.header.stamp.to_nsec()
            if k in cls.by_stamp:
                raise AssertionError(f"two predictions with stamp {k}")
            cls.by_stamp[k] = m
        print(f"realdata: played and recorded {len(cls.by_stamp)} of {len(cls.times)} steps "
              f"({cls.t_start:.1f} .. {cls.t_end:.1f} s of {cls.tracks_file}) in {time.time() - t_wall:.1f} s")

    @classmethod
    def step(cls, t):
        return int(round(float(t) / cls.dt))

    @classmethod
    def scenario_msgs(cls):
        """The recorded predictions of the slice's steps (not the handshake's empty messages)."""
        with cls.rec.lock:
            return [m for m in cls.rec.msgs if m.header.stamp.to_nsec() in cls.key_to_t]

    def setUp(self):
        if self.skip_reason:
            self.skipTest(self.skip_reason)

    def expected_ids(self, t):
        return ids_of_classes(io.states_at(self.scenario, t), self.classes)

    # --- lockstep and structure -------------------------------------------------------------

    def test_lockstep_every_step_predicted(self):
        self.assertTrue(self.finished, f"the scenario player did not finish ({PLAYER}/finished never set)")
        steps = rospy.get_param(PLAYER + "/steps")
        timeouts = rospy.get_param(PLAYER + "/lockstep_timeouts")
        print(f"lockstep: {steps} steps played, {timeouts} timed out, {len(self.by_stamp)} predictions recorded")
        self.assertEqual(steps, len(self.times), "steps played")
        self.assertEqual(timeouts, 0, "steps not answered in lockstep (the player's log says which)")
        missing = sorted(self.key_to_t[k] for k in set(self.key_to_t) - set(self.by_stamp))
        self.assertEqual(missing, [], "steps without a prediction")

    def test_every_vehicle_predicted_well_formed(self):
        K, dt = self.cfg["num_modes"], self.cfg["dt"]
        self.assertGreater(len(self.rec.msgs), 0, "no prediction at all")
        for m in list(self.rec.msgs):   # the handshake's empty messages too: they yield no object
            check_prediction_structure(self, m, K, dt, "map")
            k = m.header.stamp.to_nsec()
            want = self.expected_ids(self.key_to_t[k]) if k in self.key_to_t else []
            self.assertEqual(sorted(o.id for o in m.objects), want,
                             f"t={m.header.stamp.to_sec() - self.offset:.3f}")

    # --- accuracy against ground truth -----------------------------------------------------

    def errors(self):
        """Per prediction with a full history (inside the played slice) and a full ground-truth
        future: (network minADE, minFDE, fallback, constant-velocity ADE, FDE)."""
        hist = self.cfg["hist_steps"]
        first = self.step(self.times[0])
        rows, T = [], 0
        for k, m in sorted(self.by_stamp.items()):
            s_now = self.step(self.key_to_t[k])
            if s_now - hist + 1 < first:   # the player sent nothing before t_start
                continue
            for o in m.objects:
                if not all((o.id, s_now - j) in self.gt for j in range(hist)):
                    continue
                T = len(o.trajectories[0].poses)
                fut = [self.gt.get((o.id, s_now + i + 1)) for i in range(T)]
                if any(f is None for f in fut):
                    continue
                truth = np.array([f[0] for f in fut])
                modes = np.array([[[p.pose.position.x, p.pose.position.y] for p in tr.poses]
                                  for tr in o.trajectories])
                d = np.linalg.norm(modes - truth[None], axis=2)
                p, yaw, speed = self.gt[(o.id, s_now)]
                cv = p[None] + (speed * self.dt * np.arange(1, T + 1))[:, None] * np.array([math.cos(yaw), math.sin(yaw)])
                dcv = np.linalg.norm(cv - truth, axis=1)
                rows.append((float(d.mean(axis=1).min()), float(d[:, -1].min()), bool(o.fallback),
                             float(dcv.mean()), float(dcv[-1])))
        return np.array(rows, dtype=float).reshape(-1, 5), T

    def test_network_accuracy_against_ground_truth_and_constant_velocity(self):
        rows, T = self.errors()
        n = len(rows)
        self.assertGreater(n, 0, "no prediction with a full history and ground-truth future")
        ade, fde, fallback, cv_ade, cv_fde = (float(c) for c in rows.mean(axis=0))
        print(f"realdata accuracy: n={n} predictions ({T * self.dt:.1f} s horizon, K={self.cfg['num_modes']}), "
              f"network share {1 - fallback:.3f}: network minADE {ade:.3f} m minFDE {fde:.3f} m; "
              f"constant velocity ADE {cv_ade:.3f} m FDE {cv_fde:.3f} m")
        self.assertGreaterEqual(n, MIN_PREDICTIONS, "too few predictions with a full history and future")
        self.assertAlmostEqual(T * self.dt, 3.0, places=6, msg="horizon")
        self.assertGreaterEqual(1 - fallback, MIN_NETWORK_SHARE, "share of predictions by the network")
        self.assertLess(ade, NETWORK_MEAN_MIN_ADE, "network mean minADE over its bound")
        self.assertLess(fde, NETWORK_MEAN_MIN_FDE, "network mean minFDE over its bound")
        self.assertLess(ade, cv_ade, "network mean minADE not below constant velocity's ADE")
        self.assertLess(fde, cv_fde, "network mean minFDE not below constant velocity's FDE")


if __name__ == "__main__":
    rospy.init_node("test_realdata")
    rostest.rosrun("gohome", "realdata", RealData)
