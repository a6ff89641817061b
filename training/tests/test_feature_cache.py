"""The INTERACTION tree reader, the whole-file splits and the on-disk feature cache, on a small
synthetic tree written in the INTERACTION layout (<tree>/<LOCATION>/vehicle_tracks_NNN.csv[.xz],
maps/<LOCATION>.osm)."""
import lzma
import os
import shutil

import numpy as np
import pytest
import torch

from conftest import SMALL_MODEL
from gohome_training import _core
from gohome_training.featurizer import model_config
from gohome_training.data import SampleDataset, collate, enumerate_samples, source_files
from gohome_training.datasets import DatasetError, load, splits
from gohome_training.datasets.augment import with_mirrored
from gohome_training.datasets.registry import read_source_file
from gohome_training.feature_cache import CachedDataset, FeatureCache, cells_for_top_lanes
from gohome_training.modules.gohome import GOHOME
from gohome_training.train import WindowOrder, load_config, run


def _write_scene(folder, maps, location, index, layout, seed, xz=False):
    opt = _core.synthetic.Options()
    opt.layout = _core.synthetic.layout_from_string(layout)
    opt.seed = seed
    opt.num_agents = 6
    opt.duration = 9.0
    scene = _core.synthetic.generate(opt)
    (folder / location).mkdir(parents=True, exist_ok=True)
    maps.mkdir(parents=True, exist_ok=True)
    osm = maps / f"{location}.osm"
    if not osm.exists():
        _core.synthetic.write_lanelet2_osm(str(osm), scene.lanelets)
    csv = folder / location / f"vehicle_tracks_{index:03d}.csv"
    _core.synthetic.write_interaction_csv(str(csv), scene.agents)
    if xz:
        with open(csv, "rb") as src, lzma.open(str(csv) + ".xz", "wb") as dst:
            shutil.copyfileobj(src, dst)
        csv.unlink()
        return csv.with_name(csv.name + ".xz")
    return csv


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    tracks, maps = root / "interaction" / "recorded_trackfiles", root / "interaction" / "maps"
    _write_scene(tracks, maps, "SYN_A", 0, "intersection4", 1)
    _write_scene(tracks, maps, "SYN_A", 1, "intersection4", 2, xz=True)
    _write_scene(tracks, maps, "SYN_B", 0, "roundabout", 3, xz=True)
    return root


@pytest.fixture(scope="module")
def cfg():
    return model_config(SMALL_MODEL)


def test_xz_reads_as_the_plain_csv(tree, tmp_path):
    xz = tree / "interaction/recorded_trackfiles/SYN_A/vehicle_tracks_001.csv.xz"
    plain = tmp_path / "SYN_A" / "vehicle_tracks_001.csv"
    plain.parent.mkdir()
    plain.write_bytes(lzma.decompress(xz.read_bytes()))
    maps = tree / "interaction/maps"
    (a,), _ = load("interaction", [xz], maps)
    (b,), _ = load("interaction", [plain], maps)
    assert a.name == b.name == "SYN_A/vehicle_tracks_001"
    assert len(a.tracks) == len(b.tracks) > 0
    for ta, tb in zip(a.tracks, b.tracks):
        assert ta.id == tb.id and np.array_equal(ta.xy, tb.xy) and np.array_equal(ta.t, tb.t)


def test_tree_source_finds_maps_by_location_and_selects_locations(tree):
    files = source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,"
                         f"map={tree}/interaction/maps")
    assert [(f.path.parent.name, f.map_path.name) for f in files] == [
        ("SYN_A", "SYN_A.osm"), ("SYN_A", "SYN_A.osm"), ("SYN_B", "SYN_B.osm")]
    only_b = source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,"
                          f"map={tree}/interaction/maps,locations=SYN_B")
    assert [f.path.name for f in only_b] == ["vehicle_tracks_000.csv.xz"]
    with pytest.raises(DatasetError, match="SYN_C"):
        source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,locations=SYN_C")


def test_location_without_map_and_foreign_file_are_named(tree, tmp_path):
    lone = tmp_path / "tracks" / "SYN_NOMAP"
    lone.mkdir(parents=True)
    f = lone / "vehicle_tracks_000.csv"
    shutil.copy(tree / "interaction/recorded_trackfiles/SYN_A/vehicle_tracks_000.csv", f)
    with pytest.raises(DatasetError, match=r"SYN_NOMAP/vehicle_tracks_000\.csv: no map SYN_NOMAP\.osm"):
        source_files(f"interaction:inputs={tmp_path / 'tracks'},map={tree}/interaction/maps")
    other = tmp_path / "SYN_A" / "vehicle_tracks_005.csv.xz"
    other.parent.mkdir()
    with lzma.open(other, "wt") as fh:
        fh.write("a,b,c\n1,2,3\n")
    with pytest.raises(DatasetError, match=r"vehicle_tracks_005\.csv\.xz: header: missing columns"):
        load("interaction", [other], tree / "interaction/maps")
    empty = tmp_path / "SYN_A" / "vehicle_tracks_006.csv"
    empty.write_text("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n")
    with pytest.raises(DatasetError, match=r"vehicle_tracks_006\.csv: no rows after the header"):
        load("interaction", [empty], tree / "interaction/maps")


def test_whole_file_split_rule():
    from pathlib import Path
    files = [Path(f"L/vehicle_tracks_{i:03d}.csv.xz") for i in range(16)]
    s = splits.interaction_split(files)
    assert s["test"] == [files[-1]]
    assert s["val"] == [files[0], files[7], files[14]]
    assert sorted(s["train"] + s["val"] + s["test"]) == files
    few = splits.interaction_split(files[:3])
    assert few["test"] == [] and few["val"] == [files[0]] and few["train"] == files[1:3]


def test_splits_are_disjoint_whole_files_on_real_data():
    root = splits.data_root()
    if not (root / splits.INTERACTION_TRACKS).is_dir():
        pytest.skip(f"real data {root} absent (see ../shared/data/README.md)")
    parts = {w: {f.path for f in splits.split_files(w, parts=("interaction",))} for w in splits.SPLITS}
    assert not parts["train"] & parts["val"] and not parts["train"] & parts["test"]
    assert not parts["val"] & parts["test"]
    locations = {p.parent.name for p in parts["train"] | parts["val"] | parts["test"]}
    assert len(locations) == 10
    assert {p.parent.name for p in parts["val"]} == locations  # a file of every location
    assert root / splits.EP0_TRACKS in parts["val"]


def _in_memory(source, cfg):
    scs, _ = read_source_file(source)
    return SampleDataset(enumerate_samples(scs, cfg, stride=10), cfg, with_cells=False).prepare()


def _equal_items(a, b):
    for k, v in b.items():
        if k == "relations":
            assert all(np.array_equal(x, y) for x, y in zip(a[k], v))
        elif k not in ("graph", "index", "gt_valid"):
            assert np.array_equal(np.asarray(a[k]), np.asarray(v)), k


@pytest.mark.parametrize("mirror", [False, True])
def test_cache_items_equal_the_featurizer_output(tree, tmp_path, cfg, mirror):
    files = source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,"
                         f"map={tree}/interaction/maps", mirror=mirror)
    shards = FeatureCache(tmp_path, cfg, 10).ensure(files, workers=2)
    ds = CachedDataset(shards, cfg)
    refs = [_in_memory(f, cfg) for f in files]
    assert len(ds) == sum(len(r) for r in refs) > 0
    i = 0
    for r in refs:
        for j in range(len(r)):
            _equal_items(ds[i], r[j])
            assert ds.sample_id(i) == r.sample_id(j)
            i += 1
    if mirror:
        assert ds.sample_id(len(ds) - 1).split("/")[1].endswith("~mirror")
    # One lane graph per distinct map: the two SYN_A files share theirs (and so do their mirrors).
    assert len(ds._graph_source) == (4 if mirror else 2)


def test_cache_items_of_a_lane_frame_config_carry_the_featurizer_lane_local(tree, tmp_path, cfg):
    """lane_local is not cached (a function of the map): the dataset gathers it from a per-graph
    table, and must give the featurizer's rows, in the item's lane order."""
    lane_cfg = dict(cfg, lane_frame="lane")
    files = source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,"
                         f"map={tree}/interaction/maps")
    ds = CachedDataset(FeatureCache(tmp_path, lane_cfg, 10).ensure(files, workers=1), lane_cfg)
    refs = [_in_memory(f, lane_cfg) for f in files]
    i = 0
    for r in refs:
        for j in range(len(r)):
            item, ref = ds[i], r[j]
            assert "lane_local" in ref and item["lane_local"].shape == ref["lane_local"].shape
            _equal_items(item, ref)
            i += 1
    assert i == len(ds) > 0


def test_cache_is_reused_and_rebuilt_when_its_inputs_change(tree, tmp_path, cfg):
    src = tmp_path / "tracks" / "SYN_A"
    src.mkdir(parents=True)
    f = src / "vehicle_tracks_000.csv"
    shutil.copy(tree / "interaction/recorded_trackfiles/SYN_A/vehicle_tracks_000.csv", f)
    spec = f"interaction:inputs={f},map={tree}/interaction/maps"
    cache = FeatureCache(tmp_path / "cache", cfg, 10)
    (first,) = cache.ensure(source_files(spec))
    stamp = os.stat(first.folder / "meta.json").st_mtime_ns
    (again,) = cache.ensure(source_files(spec))
    assert again.folder == first.folder and os.stat(again.folder / "meta.json").st_mtime_ns == stamp
    # Another window stride or model config: another shard.
    assert FeatureCache(tmp_path / "cache", cfg, 20).folder(source_files(spec)[0]) != first.folder
    other_cfg = dict(cfg, input_range=64.0)
    assert FeatureCache(tmp_path / "cache", other_cfg, 10).folder(source_files(spec)[0]) != first.folder
    # The same file name with other contents: another shard.
    lines = f.read_text().splitlines()
    f.write_text("\n".join(lines[:-50]) + "\n")
    (changed,) = cache.ensure(source_files(spec))
    assert changed.folder != first.folder and changed.n <= first.n
    assert cache.prune([changed.folder]) == [first.folder] and not first.folder.exists()


def test_top_lane_cells_give_the_all_lane_forward(tree, tmp_path, cfg):
    files = source_files(f"interaction:inputs={tree}/interaction/recorded_trackfiles,"
                         f"map={tree}/interaction/maps")
    ds = CachedDataset(FeatureCache(tmp_path, cfg, 10).ensure(files[:1]), cfg)
    scs, _ = read_source_file(files[0])
    full = SampleDataset(enumerate_samples(scs, cfg, stride=10), cfg, with_cells=True).prepare()
    torch.manual_seed(0)
    model = GOHOME(cfg).eval()
    fz = _core.Featurizer(_core.ModelConfig.from_json(__import__("json").dumps(cfg)))
    idx = list(range(min(6, len(ds))))
    cached = collate([ds[i] for i in idx])
    ref = collate([full[i] for i in idx])
    priority = 2.0 * ref["lane_positive"]
    with torch.no_grad():
        a = model(cached, priority, lambda top: cells_for_top_lanes(fz, ds.lane_graph, cached, top))
        b = model(ref, priority)
    assert torch.equal(a["top_lanes"], b["top_lanes"])
    assert torch.equal(a["heatmap"], b["heatmap"])
    assert torch.equal(a["cell_geom"], b["cell_geom"])


def test_window_order_covers_each_pass_and_splits_ranks():
    n, per = 10, 4
    order = WindowOrder(n, seed=3, per_epoch=per)
    stream = []
    for e in range(5):
        order.set_epoch(e)
        stream.extend(list(order))
    assert sorted(stream[:n]) == list(range(n))  # the first pass, over epochs 0-2
    order.set_epoch(1, skip=2)
    assert list(order) == stream[6:8]
    ranks = [WindowOrder(n, seed=3, per_epoch=per, rank=r, world=2) for r in (0, 1)]
    for r in ranks:
        r.set_epoch(1)
    assert sorted(list(ranks[0]) + list(ranks[1])) == sorted(stream[4:8])


@pytest.mark.slow
def test_budgeted_run_resumed_after_every_step_matches_an_uninterrupted_one(tree, tmp_path):
    base = [f"data=interaction:inputs={tree}/interaction/recorded_trackfiles,map={tree}/interaction/maps",
            "val_data=null", f"samples.cache_dir={tmp_path / 'cache'}", "train.batch_size=8",
            "train.num_workers=0", "train.progress=false", "train.epochs=2", "train.samples_per_epoch=24",
            "train.lr_milestones=[1]"]

    def cfg_for(out, *extra):
        c = load_config(None, base + [f"out_dir={out}", *extra])
        c["model"] = dict(SMALL_MODEL)
        return c

    whole = run(cfg_for(tmp_path / "whole"))
    assert whole["complete"] and whole["global_step"] == 6
    pieces = []
    for _ in range(10):
        s = run(cfg_for(tmp_path / "pieces", "train.budget_minutes=0", "resume=auto"))
        pieces.extend(s["step_losses"])
        if s["complete"]:
            break
    assert s["complete"] and len(pieces) == 6  # one step per run: stopped by the budget
    assert pieces == whole["step_losses"]
    a = torch.load(tmp_path / "whole" / "checkpoint_last.pt", weights_only=False)["model"]
    b = torch.load(tmp_path / "pieces" / "checkpoint_last.pt", weights_only=False)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    hist = [l for l in (tmp_path / "pieces" / "metrics.jsonl").read_text().splitlines() if l]
    assert len(hist) == 2


def test_resume_with_another_number_of_processes_is_refused(tree, tmp_path):
    cfg = load_config(None, [f"data=interaction:inputs={tree}/interaction/recorded_trackfiles,"
                             f"map={tree}/interaction/maps", "val_data=null", f"out_dir={tmp_path / 'run'}",
                             f"samples.cache_dir={tmp_path / 'cache'}", "train.batch_size=8",
                             "train.num_workers=0", "train.progress=false", "train.budget_minutes=0",
                             "resume=auto"])
    cfg["model"] = dict(SMALL_MODEL)
    assert not run(cfg)["complete"]
    path = tmp_path / "run" / "checkpoint_last.pt"
    ckpt = torch.load(path, weights_only=False)
    assert ckpt["world"] == 1
    ckpt["world"] = 2
    torch.save(ckpt, path)
    with pytest.raises(ValueError, match="trained by 2 process"):
        run(cfg)


def test_validation_reports_minfde_per_location(tree, tmp_path):
    spec = f"interaction:inputs={tree}/interaction/recorded_trackfiles,map={tree}/interaction/maps"
    cfg = load_config(None, [f"data={spec}", f"val_data={spec}", f"out_dir={tmp_path / 'run'}",
                             f"samples.cache_dir={tmp_path / 'cache'}", "train.batch_size=8",
                             "train.num_workers=0", "train.progress=false", "train.max_steps=1",
                             "eval.max_samples=1000"])
    cfg["model"] = dict(SMALL_MODEL)
    record = run(cfg)["history"][-1]
    per = {k: v for k, v in record.items() if k.startswith("val/minFDE6/")}
    assert set(per) == {"val/minFDE6/interaction/SYN_A", "val/minFDE6/interaction/SYN_B"}
    # The pooled minFDE is the window-weighted mean of the groups'.
    ds = CachedDataset(FeatureCache(tmp_path / "cache", model_config(SMALL_MODEL), 10).ensure(source_files(spec)),
                       model_config(SMALL_MODEL))
    n = {g: sum(ds.group_of(i) == g for i in range(len(ds))) for g in ("interaction/SYN_A", "interaction/SYN_B")}
    pooled = sum(per[f"val/minFDE6/{g}"] * n[g] for g in n) / sum(n.values())
    assert pooled == pytest.approx(record["val/minFDE6"])
