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


def run(tmp_path, capsys, *tables):
    paths = []
    for name, rows in zip("abc", tables):
        p = tmp_path / f"{name}.json"
        p.write_text(json.dumps(rows))
        paths.append(str(p))
    rc = choose_settings.main(paths)
    return rc, capsys.readouterr().out.split()


def test_lowest_fde_within_the_miss_rate_target(tmp_path, capsys):
    rows = [row(12, 1.8, 1.10, 0.035), row(16, 1.8, 1.05, 0.041), row(12, 1.2, 1.07, 0.04, steps=3)]
    rc, out = run(tmp_path, capsys, rows)
    # 16 / 1.8 has the lowest minFDE but misses 4.1 % > 4 %: the next best within 4 % wins.
    assert rc == 0 and out == ["0", "12", "1.2", "3"]


def test_rows_within_a_millimetre_go_to_the_cheaper_setting(tmp_path, capsys):
    # All rows miss more than 4 %, so all compete. 0.6237, 0.6231 and 0.6229 m are within a
    # millimetre of each other: fewer top lanes wins over a lower minFDE and one missed window
    # fewer, and at equal top_k fewer mean-shift steps (16 lanes, 3 steps over 4); a minFDE a
    # millimetre or more lower beats them all.
    rows = [row(24, 1.0, 0.6231, 0.0500, steps=3), row(16, 1.0, 0.6237, 0.0503, steps=3),
            row(16, 1.0, 0.6229, 0.0510, steps=4), row(12, 1.0, 0.6240, 0.0490, steps=3)]
    rc, out = run(tmp_path, capsys, rows)
    assert rc == 0 and out == ["0", "16", "1.0", "3"]  # 12 lanes: 1.1 mm above the best, not level
    rc, out = run(tmp_path, capsys, rows + [row(24, 1.0, 0.6218, 0.0520, steps=4)])
    assert rc == 0 and out == ["0", "24", "1.0", "4"]
    # within a millimetre, at equal cost: the lower MR6
    rc, out = run(tmp_path, capsys, [row(16, 1.2, 0.6231, 0.0300), row(16, 1.0, 0.6235, 0.0200)])
    assert rc == 0 and out == ["0", "16", "1.0", "0"]


def test_no_row_within_the_target_takes_the_lowest_fde(tmp_path, capsys):
    rows = [row(12, 1.8, 1.10, 0.06), row(16, 1.4, 1.05, 0.09)]
    rc, out = run(tmp_path, capsys, rows)
    assert rc == 0 and out == ["0", "16", "1.4", "0"]


def test_the_model_whose_choice_is_better_is_the_default(tmp_path, capsys):
    a = [row(12, 1.8, 1.00, 0.06)]               # lower minFDE, but outside the MR target
    b = [row(16, 1.4, 1.10, 0.03)]
    rc, out = run(tmp_path, capsys, a, b)
    assert rc == 0 and out == ["1", "16", "1.4", "0"]


def test_a_table_without_interaction_rows_is_refused(tmp_path, capsys):
    bad = [{"top_k": 12, "radius": 1.8, "mean_shift_steps": 0, "commonroad": {"minFDE": 1.0, "MR": 0.0}}]
    rc, _ = run(tmp_path, capsys, bad)
    assert rc == 1
