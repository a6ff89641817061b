#!/usr/bin/env python3
"""rostest: predictions of a played scenario, checked against the scenario file's ground truth
and against a reviewed golden output.

The player runs in lockstep (scripts/scenario_player ~lockstep_topics) with this test's
acknowledgements (~ack/network, ~ack/physics: the stamp of each prediction this test has
recorded): every tracks message is predicted by both predictors, and recorded here, before the
next one is sent, so each prediction's history, and so its numbers, depend on the scenario alone,
not on the load of the machine. The scenario is played twice (~loops 2).

- lockstep: every step of both loops answered by both predictors, none timed out;
- physics predictor (every target on the fallback): minADE/minFDE against ground truth under
  bounds, and the first predicted point next to where the object really was 0.1 s later - both
  fail if a frame, a stamp or the history went wrong anywhere between player and message;
- network predictor (the bundled model): predicts exactly the vehicles present, every message
  well formed, minADE/minFDE against ground truth under bounds (independent of the golden file);
- golden output: every (stamp, object) of test/ros/golden/regression.json is found in the first
  loop, with the same fallback flag, the same probabilities (1e-5) and the same points (1e-3 m).
  The file stores the sha256 of the weights and of the scenario it was recorded with; a mismatch
  fails and names the command that re-records it (scripts/record_golden.sh);
- loops: both predictors log that time went backwards and cleared the history, and the second
  loop's predictions equal the first loop's at the same scenario times.

With ~record_golden true (scripts/record_golden.sh) the golden test writes the file instead,
after the ground-truth bounds and the lockstep checks passed on this very run.
"""
import json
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
from rostest_util import (Recorder, RosoutCollector, check_prediction_structure,  # noqa: E402
                          connect_then_ack, ids_of_classes, model_config, predicted_classes,
                          sha256, stamp_key, wait_player_finished)

from gohome.msg import PredictionArray  # noqa: E402

RECORD_COMMAND = "scripts/record_golden.sh"
PLAYER = "/scenario_player"
# Bounds of the physics fallback on the synthetic scenario over the 3 s horizon (docs/ros.md).
# A wrong frame (odom is 36 m and 0.5 rad off) or a stale history gives errors an order of
# magnitude larger.
MEAN_MIN_ADE = 1.5   # measured 0.48 m (n=308, lockstep: the same)
MEAN_MIN_FDE = 3.0   # measured 0.93 m
FIRST_POINT = 1.0    # measured 0.25 m; m between the first predicted point and the truth at t_now + dt
# Bounds of the bundled model (minADE/minFDE over its K = 6 modes) on this synthetic scene; they
# hold whatever the golden file says. The synthetic traffic keeps its speed through intersections
# and never yields, which real drivers do. The bundled model (stage 2 with wide lanelets split,
# models/runs/interaction10_sublanes after its 40 epochs, 2026-12-25; sha256 in the golden file)
# measures minADE 0.868 m, minFDE 1.437 m over 308 predictions (lockstep: the same; its epoch 20,
# bundled before, 0.900 / 1.573 m), worse here than the physics fallback (0.48 / 0.93 m) and than
# the stage-1 model (0.793 / 1.226 m), while on real validation traffic it is far better
# (docs/results.md: 0.464 m minFDE6 pooled, against 0.629 m); the target-frame model before those
# measured 1.114 / 2.343 m. The bounds, about 1.4 to 1.5 x the measurement, stay far under what a wrong frame or a stale history gives (tens of
# metres). A new model that is worse fails here: review it, then move the bounds with the new
# measurement (scripts/record_golden.sh prints it).
NETWORK_MEAN_MIN_ADE = 1.25
NETWORK_MEAN_MIN_FDE = 2.20
# Golden comparison: the C++ core is deterministic and every history is fixed by lockstep.
GOLDEN_TOL_M = 1e-3
GOLDEN_TOL_P = 1e-5
GOLDEN_POSE_STEP = 10   # the golden file keeps every 10th pose of each mode (1 s apart), the end included
LOOP_TOL = 1e-6         # m and probability: second loop against the first


class Regression(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.offset = rospy.get_param("~time_offset")
        cls.loops = rospy.get_param("~loops")
        cls.scenario_file = rospy.get_param("~scenario_file")
        cls.scenario, _ = io.load_scenario(cls.scenario_file)
        cls.times = io.timestamps(cls.scenario)
        cls.key_to_t = {stamp_key(cls.offset, t): t for t in cls.times}
        cls.weights = {"network": rospy.get_param("~network_weights"),
                       "physics": rospy.get_param("~physics_weights")}
        for ns, w in cls.weights.items():
            if not os.path.exists(w):
                raise AssertionError(f"{ns} predictor weights {w} missing (the network runs the bundled model)")
        cls.cfg = {ns: model_config(w) for ns, w in cls.weights.items()}
        cls.classes = predicted_classes("/network/predictor")
        cls.log = RosoutCollector()
        cls.rec = {ns: Recorder(f"/{ns}/gohome/predictions", PredictionArray) for ns in ("network", "physics")}
        # The player's lockstep waits on our acknowledgements (regression.test).
        connect_then_ack(cls.rec)
        # The player says when it is done (~finished); its lockstep waited for both predictors.
        cls.finished = wait_player_finished(PLAYER, 200.0)
        want = cls.loops * len(cls.times)
        for r in cls.rec.values():   # our own subscriptions may lag the player's by a few messages
            end = time.time() + 20
            while time.time() < end and len(cls.scenario_msgs(r)) < want:
                time.sleep(0.05)
        # Per predictor, per loop: {stamp (ns): message}. A loop starts where time goes back.
        cls.by_loop = {}
        for ns, r in cls.rec.items():
            loops, last = [], None
            for m in cls.scenario_msgs(r):
                k = m.header.stamp.to_nsec()
                if last is None or k <= last:
                    loops.append({})
                if k in loops[-1]:
                    raise AssertionError(f"{ns}: two predictions with stamp {k} in one loop")
                loops[-1][k] = m
                last = k
            cls.by_loop[ns] = loops

    @classmethod
    def scenario_msgs(cls, rec):
        """The recorded predictions of scenario steps (not the player's empty handshake messages)."""
        with rec.lock:
            return [m for m in rec.msgs if m.header.stamp.to_nsec() in cls.key_to_t]

    def loop(self, ns, i=0):
        loops = self.by_loop[ns]
        self.assertGreater(len(loops), i, f"{ns}: no predictions of loop {i + 1}")
        return loops[i]

    def truth(self, oid, t):
        """Ground-truth (x, y) of track `oid` at scenario time t, or None."""
        for tr, i in io.states_at(self.scenario, t):
            if tr.id == oid:
                return tr.xy[i]
        return None

    def expected_ids(self, t):
        return ids_of_classes(io.states_at(self.scenario, t), self.classes)

    # --- lockstep -------------------------------------------------------------------------

    def lockstep_problems(self):
        """What went wrong with the lockstep play, or [] (also the precondition of recording)."""
        problems = []
        if not self.finished:
            return [f"the scenario player did not finish ({PLAYER}/finished never set)"]
        steps = rospy.get_param(PLAYER + "/steps")
        timeouts = rospy.get_param(PLAYER + "/lockstep_timeouts")
        if steps != self.loops * len(self.times):
            problems.append(f"the player played {steps} steps, expected {self.loops} x {len(self.times)}")
        if timeouts:
            problems.append(f"{timeouts} steps not answered in lockstep (the player's log says which)")
        for ns in self.rec:
            loops = self.by_loop[ns]
            if len(loops) != self.loops:
                problems.append(f"{ns}: {len(loops)} loops of predictions, expected {self.loops}")
            for i, lp in enumerate(loops):
                if len(lp) != len(self.times):
                    missing = sorted(self.key_to_t[k] for k in set(self.key_to_t) - set(lp))
                    problems.append(f"{ns}: loop {i + 1} has {len(lp)} of {len(self.times)} steps "
                                    f"(missing t={missing[:5]}...)")
        return problems

    def test_lockstep_every_step_predicted(self):
        problems = self.lockstep_problems()
        print(f"lockstep: {rospy.get_param(PLAYER + '/steps', 0)} steps played, "
              f"{rospy.get_param(PLAYER + '/lockstep_timeouts', -1)} timed out; predictions per loop: "
              + ", ".join(f"{ns} {[len(lp) for lp in self.by_loop[ns]]}" for ns in self.rec))
        self.assertEqual(problems, [])

    # --- structure and ground truth -------------------------------------------------------

    def test_network_predicts_every_vehicle(self):
        K, dt = self.cfg["network"]["num_modes"], self.cfg["network"]["dt"]
        msgs = self.rec["network"].msgs
        self.assertGreater(len(msgs), len(self.times), "network: most steps were not predicted")
        for m in msgs:   # the handshake's empty messages too: they must yield no object
            check_prediction_structure(self, m, K, dt, "map")
            t = m.header.stamp.to_sec() - self.offset
            self.assertEqual(sorted(o.id for o in m.objects), self.expected_ids(t), f"t={t:.3f}")

    def errors(self, msgs, fallback=None):
        """(minADE list, minFDE list, first-point errors, horizon) over the predictions whose full
        ground-truth future is in the scenario file."""
        horizon = None
        ades, fdes, firsts = [], [], []
        for m in msgs:
            t_now = m.header.stamp.to_sec() - self.offset
            if t_now < self.times[0] + 1.0:   # histories still filling
                continue
            for o in m.objects:
                if fallback is not None:
                    self.assertEqual(o.fallback, fallback, f"object {o.id} at t={t_now:.2f}: fallback flag")
                stamps = [ps.header.stamp.to_sec() - self.offset for ps in o.trajectories[0].poses]
                horizon = stamps[-1] - t_now
                gt = [self.truth(o.id, s) for s in stamps]
                if gt[0] is not None:
                    p = o.trajectories[0].poses[0].pose.position
                    firsts.append(math.hypot(p.x - gt[0][0], p.y - gt[0][1]))
                if any(g is None for g in gt):
                    continue  # the object leaves before the horizon: no full ground truth
                gt = np.array(gt)
                errs = [np.linalg.norm(np.array([[ps.pose.position.x, ps.pose.position.y]
                                                 for ps in tr.poses]) - gt, axis=1)
                        for tr in o.trajectories]
                ades.append(min(e.mean() for e in errs))
                fdes.append(min(e[-1] for e in errs))
        return ades, fdes, firsts, horizon

    def test_physics_against_ground_truth(self):
        K, dt = self.cfg["physics"]["num_modes"], self.cfg["physics"]["dt"]
        msgs = list(self.loop("physics").values())
        self.assertGreater(len(msgs), len(self.times) // 2, "physics: most steps were not predicted")
        for m in msgs:
            check_prediction_structure(self, m, K, dt, "map")
        ades, fdes, firsts, horizon = self.errors(msgs, fallback=True)
        self.assertGreater(len(ades), 20, "too few predictions with a full ground-truth future")
        mean_ade, mean_fde = float(np.mean(ades)), float(np.mean(fdes))
        print(f"physics fallback vs ground truth: n={len(ades)} horizon {horizon:.1f} s "
              f"minADE={mean_ade:.3f} m minFDE={mean_fde:.3f} m first-point max={max(firsts):.3f} m")
        self.assertLess(max(firsts), FIRST_POINT)
        self.assertLess(mean_ade, MEAN_MIN_ADE)
        self.assertLess(mean_fde, MEAN_MIN_FDE)

    def network_accuracy(self):
        """(n, mean minADE, mean minFDE) of the network's first loop against ground truth."""
        ades, fdes, _, _ = self.errors(list(self.loop("network").values()))
        self.assertGreater(len(ades), 20, "too few predictions with a full ground-truth future")
        return len(ades), float(np.mean(ades)), float(np.mean(fdes))

    def test_network_against_ground_truth(self):
        n, ade, fde = self.network_accuracy()
        print(f"bundled model vs ground truth (K={self.cfg['network']['num_modes']}): n={n} "
              f"minADE={ade:.3f} m (bound {NETWORK_MEAN_MIN_ADE}) minFDE={fde:.3f} m "
              f"(bound {NETWORK_MEAN_MIN_FDE})")
        self.assertLess(ade, NETWORK_MEAN_MIN_ADE, "bundled model: mean minADE against ground truth")
        self.assertLess(fde, NETWORK_MEAN_MIN_FDE, "bundled model: mean minFDE against ground truth")

    # --- loops ----------------------------------------------------------------------------

    def test_second_loop_repeats_first(self):
        self.assertGreaterEqual(self.loops, 2, "the launch plays one loop only")
        for ns in self.rec:
            end = time.time() + 10
            while True:
                lines = self.log.matching("time went backwards")
                mine = [l for l in lines if l[1].startswith(f"/{ns}/")]
                if mine or time.time() > end:
                    break
                time.sleep(0.05)
            self.assertTrue(mine, f"{ns}: no 'time went backwards' log line (seen: {[l[1] for l in lines]})")
            self.assertIn("track history cleared", mine[0][2])
            first, second = self.loop(ns, 0), self.loop(ns, 1)
            self.assertEqual(sorted(first), sorted(second), f"{ns}: the loops predicted other steps")
            compared = 0
            for k, a in first.items():
                b, t = second[k], self.key_to_t[k]
                self.assertEqual([o.id for o in a.objects], [o.id for o in b.objects], f"{ns} t={t}")
                for oa, ob in zip(a.objects, b.objects):
                    self.assertEqual((oa.fallback, len(oa.trajectories)), (ob.fallback, len(ob.trajectories)),
                                     f"{ns} t={t} object {oa.id}")
                    for ta, tb in zip(oa.trajectories, ob.trajectories):
                        self.assertLess(abs(ta.probability - tb.probability), LOOP_TOL, f"{ns} t={t} object {oa.id}")
                        pa = np.array([[p.pose.position.x, p.pose.position.y] for p in ta.poses])
                        pb = np.array([[p.pose.position.x, p.pose.position.y] for p in tb.poses])
                        self.assertLess(float(np.abs(pa - pb).max()), LOOP_TOL, f"{ns} t={t} object {oa.id}")
                    compared += 1
            print(f"loops: {ns}: {compared} (stamp, object) predictions of loop 2 equal loop 1")
            self.assertGreater(compared, len(self.times))

    # --- golden output --------------------------------------------------------------------

    def golden_entries(self):
        """The network's first loop as golden entries: per stamp and object, the fallback flag,
        the probabilities and every GOLDEN_POSE_STEP-th point of each mode (the end included)."""
        steps = self.cfg["network"]["future_steps"]
        idx = sorted(set(range(GOLDEN_POSE_STEP - 1, steps, GOLDEN_POSE_STEP)) | {steps - 1})
        out = []
        for k, m in sorted(self.loop("network").items()):
            objs = {}
            for o in m.objects:
                objs[str(o.id)] = {
                    "fallback": bool(o.fallback),
                    "p": [round(tr.probability, 8) for tr in o.trajectories],
                    "xy": [[[round(tr.poses[i].pose.position.x, 5), round(tr.poses[i].pose.position.y, 5)]
                            for i in idx] for tr in o.trajectories]}
            out.append({"t": round(self.key_to_t[k], 6), "objects": objs})
        return idx, out

    def record_golden(self, path, weights_sha, scenario_sha, map_sha):
        problems = self.lockstep_problems()
        self.assertEqual(problems, [], "refusing to record the golden file from this run")
        n, ade, fde = self.network_accuracy()
        self.assertLess(ade, NETWORK_MEAN_MIN_ADE, "refusing to record: minADE over its bound")
        self.assertLess(fde, NETWORK_MEAN_MIN_FDE, "refusing to record: minFDE over its bound")
        idx, entries = self.golden_entries()
        doc = {
            "about": "Golden output of the bundled model on the regression scenario (test/ros/"
                     "regression.test, lockstep, first loop). Re-record with: " + RECORD_COMMAND,
            "weights": "models/gohome_interaction.safetensors",
            "weights_sha256": weights_sha,
            "scenario_sha256": scenario_sha,
            "map_sha256": map_sha,
            "time_offset": self.offset,
            "pose_indices": idx,
            "measured": {"steps": len(entries), "objects": sum(len(e["objects"]) for e in entries),
                         "n_ground_truth": n, "mean_minADE": round(ade, 4), "mean_minFDE": round(fde, 4)},
        }
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:   # one line per stamp: reviewable diffs
            f.write(json.dumps(doc, indent=1)[:-2] + ',\n "predictions": [\n')
            f.write(",\n".join("  " + json.dumps(e, separators=(",", ":")) for e in entries))
            f.write("\n ]\n}\n")
        print(f"RECORDED golden output: {path}: {len(entries)} stamps, {doc['measured']['objects']} "
              f"(stamp, object) entries; weights sha256 {weights_sha}; against ground truth n={n} "
              f"minADE={ade:.3f} m minFDE={fde:.3f} m. Review before committing.")

    def test_golden_output(self):
        path = rospy.get_param("~golden_file")
        weights = self.weights["network"]
        self.assertTrue(os.path.exists(weights), f"bundled weights {weights} missing")
        weights_sha = sha256(weights)
        scenario_sha = sha256(self.scenario_file)
        map_sha = sha256(rospy.get_param("~map_file"))
        if rospy.get_param("~record_golden", False):
            self.record_golden(path, weights_sha, scenario_sha, map_sha)
            return
        self.assertTrue(os.path.exists(path), f"{path} missing: record it with {RECORD_COMMAND}")
        with open(path) as f:
            ref = json.load(f)
        if ref["weights_sha256"] != weights_sha:
            self.fail(f"golden recorded with weights {ref['weights_sha256']}, bundled weights are "
                      f"{weights_sha}: re-record with {RECORD_COMMAND}")
        for what, mine in (("scenario", scenario_sha), ("map", map_sha)):
            if ref[f"{what}_sha256"] != mine:
                self.fail(f"golden recorded on {what} file sha256 {ref[what + '_sha256']}, the generated "
                          f"{what} is {mine} (gohome_generate changed?): re-record with {RECORD_COMMAND}")
        idx = ref["pose_indices"]
        got = {stamp_key(self.offset, e["t"]): e for e in ref["predictions"]}
        net = self.loop("network")
        total = matched = 0
        bad = []
        for k, entry in sorted(got.items()):
            m = net.get(k)
            for oid, g in entry["objects"].items():
                total += 1
                o = next((o for o in m.objects if o.id == int(oid)), None) if m else None
                if o is None:
                    bad.append(f"t={entry['t']} object {oid}: not predicted")
                    continue
                if o.fallback != g["fallback"] or len(o.trajectories) != len(g["p"]):
                    bad.append(f"t={entry['t']} object {oid}: fallback {o.fallback} / {len(o.trajectories)} "
                               f"modes, golden {g['fallback']} / {len(g['p'])}")
                    continue
                dp = max(abs(tr.probability - p) for tr, p in zip(o.trajectories, g["p"]))
                dm = max(math.hypot(tr.poses[i].pose.position.x - xy[0], tr.poses[i].pose.position.y - xy[1])
                         for tr, pts in zip(o.trajectories, g["xy"]) for i, xy in zip(idx, pts))
                if dp > GOLDEN_TOL_P or dm > GOLDEN_TOL_M:
                    bad.append(f"t={entry['t']} object {oid}: points off by {dm:.4g} m, probabilities by {dp:.3g}")
                    continue
                matched += 1
        extra = sum(len(m.objects) for k, m in net.items()) - total
        print(f"golden output: {matched}/{total} (stamp, object) entries match (points {GOLDEN_TOL_M} m, "
              f"probabilities {GOLDEN_TOL_P}); {len(got)} stamps; predicted entries not in the golden file: {extra}")
        self.assertEqual(matched, total, f"{len(bad)} golden entries differ, e.g. {bad[:5]}")
        self.assertGreater(total, len(self.times), "the golden file has too few entries")
        self.assertEqual(len(got), len(self.times), "the golden file does not cover every step")
        self.assertEqual(extra, 0, "the network predicted objects the golden file does not have")


if __name__ == "__main__":
    rospy.init_node("test_regression")
    rostest.rosrun("gohome", "regression", Regression)
