"""scripts/choose_settings.py: the rule that picks the default model and its sampler settings."""
import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "choose_settings.py"
spec = importlib.util.spec_from_file_location("choose_settings", SCRIPT)
choose_settings = importlib.util.module_from_spec(spec)
spec.loader.exec_module(choose_settings)


def row(top_k, radius, fde, mr, steps=0):
    return {"top_k": top_k, "radius": radius, "mean_shift_steps": steps, "interaction": {"minFDE": fde, "MR": mr},
            "commonroad": {"minFDE": 0.0, "MR": 0.0}}


def run(tmp_path, capsys, a, b):
    paths = []
    for name, rows in (("a", a), ("b", b)):
        p = tmp_path / f"{name}.json"
        p.write_text(json.dumps(rows))
        paths.append(str(p))
    rc = choose_settings.main(paths)
    return rc, capsys.readouterr().out.split()


def test_lowest_fde_within_the_miss_rate_target_picks_the_default(tmp_path, capsys):
    a = [row(12, 1.8, 1.10, 0.061), row(16, 1.8, 1.16, 0.068), row(12, 1.2, 1.19, 0.12)]  # none <= 5 %
    b = [row(12, 1.8, 1.13, 0.054), row(16, 1.8, 1.131, 0.034), row(12, 1.2, 1.05, 0.054)]
    rc, out = run(tmp_path, capsys, a, b)
    # b reaches MR <= 5 % (16 / 1.8) and a does not: b is the default even though a's pick has a
    # lower minFDE; a keeps b's radius and takes its lowest minFDE there (no row meets the MR).
    assert rc == 0 and out == ["1", "16", "1.8", "0", "0", "12"]


def test_other_model_keeps_the_default_radius(tmp_path, capsys):
    a = [row(12, 1.4, 1.00, 0.04), row(12, 1.8, 1.20, 0.03)]
    b = [row(12, 1.4, 0.90, 0.04), row(16, 1.8, 1.10, 0.02), row(20, 1.4, 0.95, 0.01)]
    rc, out = run(tmp_path, capsys, a, b)
    assert rc == 0 and out == ["1", "12", "1.4", "0", "0", "12"]
    rc, _ = run(tmp_path, capsys, [row(12, 1.8, 1.0, 0.01)], [row(12, 1.4, 1.1, 0.01)])
    assert rc == 1  # the other model was never scored at the default's radius


def test_other_model_keeps_the_default_mean_shift_steps(tmp_path, capsys):
    a = [row(12, 1.8, 1.10, 0.03, steps=0), row(16, 1.8, 1.05, 0.04, steps=2), row(20, 1.8, 0.99, 0.04, steps=4)]
    b = [row(12, 1.8, 1.08, 0.04, steps=0), row(16, 1.8, 1.00, 0.05, steps=2), row(12, 1.8, 0.98, 0.06, steps=4)]
    rc, out = run(tmp_path, capsys, a, b)
    # a's best is 4 steps (0.99); b's best within 5 % is 2 steps (1.00; 4 steps misses 6 %): a is
    # the default, and b takes its best top_k among its 4-step rows (none within 5 %: all of them).
    assert rc == 0 and out == ["0", "20", "1.8", "4", "1", "12"]
    rc, _ = run(tmp_path, capsys, [row(12, 1.8, 1.0, 0.01, steps=2)], [row(12, 1.8, 1.1, 0.01, steps=0)])
    assert rc == 1  # the other model was never scored with the default's steps
