#!/usr/bin/env bash
# `pip install ./training` into a fresh virtual environment gives a working package:
#   1. the build backend (scikit-build-core) builds the extension _core itself and writes nothing
#      into the source tree;
#   2. gohome_training, its extension, its configs and the bundled model are imported / read from
#      the new environment, not from the checkout;
#   3. every console script answers --help from another folder, and gohome-predict (bundled model,
#      no --weights) and gohome-eval run end to end on a synthetic scene made by the package.
# The heavy dependencies (torch, ...) are not downloaded again: the fresh environment sees the
# wheels of .venv through a .pth file, as if they were installed (pip resolves them as present,
# and an earlier gohome_training there is "outside environment", left alone and shadowed).
# Called by scripts/run_tests.sh; `KEEP=1` keeps the temporary folder.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d /tmp/gohome-pip.XXXXXX)"
[ "${KEEP:-0}" = 1 ] || trap 'rm -rf "$tmp"' EXIT
fail() { echo "[pip] FAILED: $*"; exit 1; }
deps="$("$root/.venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
/usr/bin/python3 -m venv --system-site-packages "$tmp/venv"   # as .venv: Debian's modules too
site="$("$tmp/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
echo "$deps" > "$site/_gohome_test_deps.pth"
# The venv's own old setuptools would shadow the one torch needs; .venv's is seen instead.
"$tmp/venv/bin/pip" uninstall -q -y setuptools > /dev/null 2>&1 || true

before="$(cd "$root" && git status --porcelain --ignored training)"
echo "[pip] pip install ./training into $tmp/venv"
(cd "$root" && "$tmp/venv/bin/pip" install --no-build-isolation --no-index ./training) > "$tmp/pip.log" 2>&1 \
  || { tail -40 "$tmp/pip.log"; fail "pip install ./training"; }
after="$(cd "$root" && git status --porcelain --ignored training)"
[ "$before" = "$after" ] || { diff <(echo "$before") <(echo "$after") || true; fail "the build wrote into the source tree"; }

work="$tmp/elsewhere"
mkdir -p "$work" && cd "$work"
py="$tmp/venv/bin/python"
"$py" - "$site" <<'EOF' || fail "the package is not the installed one"
import sys
from pathlib import Path
site = sys.argv[1]
import gohome_training, gohome_training._core as core
from gohome_training import resources
for what, path in (("gohome_training", gohome_training.__file__), ("_core", core.__file__),
                   ("configs", resources.config_dir()), ("bundled model", resources.default_weights())):
    assert str(path).startswith(site), f"{what} comes from {path}, not {site}"
    assert Path(path).exists(), f"{what}: {path} missing"
    print(f"[pip] {what}: {str(path)[len(site) + 1:]}")
assert (resources.config_dir() / "default.yaml").is_file()
EOF
# The wheel carries the core's glibc-hwcaps builds: the loader takes the best one this CPU runs,
# the x86-64-v3 one when kept off AVX-512, the baseline one when kept off AVX2 as well.
while IFS= read -r mask <&3; do
  want="$(GLIBC_TUNABLES="$mask" "$root/test/hwcaps_level.sh")"
  # (and the file is the wheel's, whatever LD_LIBRARY_PATH holds: a sourced workspace has its own)
  got="$(GLIBC_TUNABLES="$mask" "$py" - "$site" <<'EOF'
import sys
from gohome_training import _core
libs = {line.split()[-1] for line in open("/proc/self/maps") if "libgohome_core" in line}
assert len(libs) == 1 and next(iter(libs)).startswith(sys.argv[1]), f"the core loaded from {libs}"
print(_core.core_build_level(), next(iter(libs))[len(sys.argv[1]) + 1:])
EOF
)" || fail "GLIBC_TUNABLES='$mask': the package's core did not load from the package"
  [ "${got%% *}" = "$want" ] || fail "GLIBC_TUNABLES='$mask': the package loaded the ${got%% *} build of the core, the loader's level is $want"
  echo "[pip] GLIBC_TUNABLES='$mask': the ${got%% *} build of the core, ${got#* }"
done 3< <("$root/test/hwcaps_level.sh" --masks)

for cli in gohome-train gohome-predict gohome-eval gohome-export gohome-cache; do
  "$tmp/venv/bin/$cli" --help > "$tmp/$cli.help" 2>&1 || { cat "$tmp/$cli.help"; fail "$cli --help"; }
  grep -q "^usage: $cli" "$tmp/$cli.help" || { cat "$tmp/$cli.help"; fail "$cli --help printed no usage"; }
done

# A synthetic scene in INTERACTION's format, from the package's own bindings.
"$py" - <<'EOF'
from gohome_training import _core
opt = _core.synthetic.Options()
opt.layout = _core.synthetic.layout_from_string("intersection4")
opt.seed, opt.num_agents, opt.duration = 2, 6, 8.0
scene = _core.synthetic.generate(opt)
_core.synthetic.write_lanelet2_osm("scene.osm", scene.lanelets)
_core.synthetic.write_interaction_csv("scene.csv", scene.agents)
EOF
"$tmp/venv/bin/gohome-predict" --format interaction --input scene.csv --map scene.osm --out predictions.csv \
  > "$tmp/predict.log" 2>&1 || { cat "$tmp/predict.log"; fail "gohome-predict with the bundled model"; }
rows=$(($(wc -l < predictions.csv) - 1))
[ "$rows" -gt 0 ] || fail "gohome-predict wrote no prediction"
"$tmp/venv/bin/gohome-eval" --predictions predictions.csv --format interaction --input scene.csv \
  --map scene.osm --out eval.json > "$tmp/eval.log" 2>&1 || { cat "$tmp/eval.log"; fail "gohome-eval"; }
"$py" - <<'EOF' || fail "gohome-eval's report"
import json, math
k6 = json.load(open("eval.json"))["datasets"]["interaction"]["k=6"]
# The bundled model on a synthetic intersection: a real model, not random weights (those are
# tens of metres off), and every target with a future scored.
assert k6["count"] > 0 and math.isfinite(k6["minFDE"]), k6
assert k6["minFDE"] < 5.0, f"minFDE6 {k6['minFDE']:.2f} m: not the trained model?"
print(f"[pip] gohome-eval: {k6['count']} targets, minFDE6 {k6['minFDE']:.2f} m")
EOF
echo "[pip] ok: $rows prediction rows from the bundled model, evaluated; source tree untouched"
