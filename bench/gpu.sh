#!/usr/bin/env bash
# Device check for the GPU backend (issue 15), for a machine with a real GPU, in one call:
# 1. the Vulkan adapters and their features;
# 2. the contact-law conformance test (≥ 10⁵ contacts against the CPU law, relative error
#    ≤ 1e-12) and the step tests (one and 200 steps of a small bed against the CPU engine,
#    run-to-run bits, resume across backends) on the device;
# 3. `tilth bench` on the settle cases (20,000 spheres), GPU and CPU (1 and all threads) in the
#    same call, JSON into $OUT (or bench-gpu/) and a table on stdout.
# 4. with PAPER_BED=FILE (the paper's bed, e.g. ~/.cache/tilth/paper-bed.json, 19 MB; making
#    it takes long), `tilth bench --case paper-relax`: the paper's 284,195-particle bed relaxing
#    before tillage, and `--case paper-cut`: the rotor cutting it (tools on the device), GPU
#    and CPU.
# Usage: [PAPER_BED=FILE] bench/gpu.sh [STEPS]   (from the repository root; needs cargo and a
# Vulkan driver)
set -euo pipefail
cd "$(dirname "$0")/.."
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
# fail rather than skip when no adapter is found
export CI=true
STEPS="${1:-2000}"
OUTDIR="${OUT:-bench-gpu}"
mkdir -p "$OUTDIR"

echo "== adapters"
if command -v nvidia-smi >/dev/null 2>&1; then
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
fi
ls /usr/share/vulkan/icd.d/ /etc/vulkan/icd.d/ 2>/dev/null || true
cargo test --release -p tilth-dem-gpu --test conformance --quiet -- --nocapture --exact print_adapters

echo "== conformance and step tests on the device"
cargo test --release -p tilth-dem-gpu -- --nocapture

echo "== tilth bench, settle cases, $STEPS steps: GPU, then CPU on 1 and $(nproc) threads"
cargo build --release -p tilth --quiet
T=target/release/tilth
"$T" bench --backend gpu --case all --steps "$STEPS" --format json > "$OUTDIR/bench-gpu.json"
"$T" bench --case all --steps "$STEPS" --threads 1 --format json > "$OUTDIR/bench-cpu-1.json"
"$T" bench --case all --steps "$STEPS" --threads "$(nproc)" --format json > "$OUTDIR/bench-cpu-n.json"
FILES="bench-gpu.json bench-cpu-1.json bench-cpu-n.json"
if [ -n "${PAPER_BED:-}" ] && [ -f "$PAPER_BED" ]; then
  echo "== tilth bench, paper-relax, 200 steps: GPU, then CPU on $(nproc) threads"
  "$T" bench --backend gpu --case paper-relax --paper-bed "$PAPER_BED" --steps 200 --format json > "$OUTDIR/paper-gpu.json"
  "$T" bench --case paper-relax --paper-bed "$PAPER_BED" --steps 200 --threads "$(nproc)" --format json > "$OUTDIR/paper-cpu-n.json"
  echo "== tilth bench, paper-cut, 200 steps: GPU, then CPU on $(nproc) threads"
  "$T" bench --backend gpu --case paper-cut --paper-bed "$PAPER_BED" --steps 200 --format json > "$OUTDIR/cut-gpu.json"
  "$T" bench --case paper-cut --paper-bed "$PAPER_BED" --steps 200 --threads "$(nproc)" --format json > "$OUTDIR/cut-cpu-n.json"
  FILES="$FILES paper-gpu.json paper-cpu-n.json cut-gpu.json cut-cpu-n.json"
fi
python3 - "$OUTDIR" $FILES <<'PY'
import json, sys, os
d = sys.argv[1]
rows = {}
for f in sys.argv[2:]:
    for r in json.load(open(os.path.join(d, f))):
        rows.setdefault(r["case"], []).append(r)
print(f'{"case":<16} {"backend":>8} {"threads":>7} {"particle-steps/s":>18}')
for case, rs in rows.items():
    for r in rs:
        print(f'{case:<16} {r.get("backend", "cpu"):>8} {r["threads"]:>7} {r["particle_steps_per_s"]:>18.3e}')
PY
