#!/usr/bin/env bash
# Device check for the GPU backend (issue 15), for a machine with a real GPU: prints the
# Vulkan adapters and their features, then runs the contact-law conformance test of
# tilth-dem-gpu on the GPU (≥ 10⁵ contacts against the CPU law, relative error ≤ 1e-12).
# Usage: bench/gpu.sh   (from the repository root; needs cargo and a Vulkan driver)
set -euo pipefail
cd "$(dirname "$0")/.."
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
# fail rather than skip when no adapter is found
export CI=true

echo "== adapters"
if command -v nvidia-smi >/dev/null 2>&1; then
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
fi
ls /usr/share/vulkan/icd.d/ /etc/vulkan/icd.d/ 2>/dev/null || true
cargo test -p tilth-dem-gpu --test conformance --quiet -- --nocapture --exact print_adapters

echo "== contact-law conformance on the device"
cargo test -p tilth-dem-gpu --test conformance -- --nocapture
