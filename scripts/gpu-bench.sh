#!/usr/bin/env bash
# gpu-bench.sh: the GL runtime (BC1 tiles) against the classical GL radiosity
# solver (float32 F texture, three Jacobi bounces) on a real GPU, headless
# through EGL, at a few sizes up to the largest that fits. Prints one markdown
# table (see docs/BENCHMARKS.md, "Runtime").
#
#   bash scripts/gpu-bench.sh                 # N = 1024 2048 4096 8192 16384 (32768 if it fits)
#   bash scripts/gpu-bench.sh 4096 8192       # chosen sizes
#   FRAMES=20 ABSENT=0.1 DECODER=2 bash scripts/gpu-bench.sh
#   RADM_EGL_PLATFORM=surfaceless bash scripts/gpu-bench.sh 512   # smoke test on Mesa
#
# Needs a C compiler and the EGL and libepoxy headers (Debian: gcc libegl-dev
# libepoxy-dev); the benchmark is compiled directly (no CMake, none of the
# bake dependencies). EGL platform: the GPU device (EGL_EXT_platform_device)
# unless RADM_EGL_PLATFORM says otherwise; the first table line names the
# renderer, so a run that fell back to a software rasteriser shows it.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
OUT=${OUT_DIR:-$ROOT/build-gpu-bench}
FRAMES=${FRAMES:-10}
ABSENT=${ABSENT:-0.0}
CC=${CC:-cc}
export RADM_EGL_PLATFORM=${RADM_EGL_PLATFORM:-device}

missing=""
command -v "$CC" >/dev/null 2>&1 || missing="$missing gcc"
for h in EGL/egl.h epoxy/gl.h GL/glcorearb.h; do
  echo "#include <$h>" | "$CC" -E -x c - >/dev/null 2>&1 || missing="$missing $h"
done
if [ -n "$missing" ]; then
  echo "gpu-bench: missing:$missing (Debian: apt-get install gcc libegl-dev libepoxy-dev libgl-dev)" >&2
  exit 3
fi

mkdir -p "$OUT"
"$CC" -std=c11 -O3 -D_POSIX_C_SOURCE=200809L -Wall \
  -I formats/radm/include -I runtime/include -I tools/radm -I tests/runtime -I tools/report/include \
  formats/radm/src/*.c runtime/src/*.c tools/radm/gl_context.c tools/report/src/classical_gl.c \
  tests/runtime/synth.c tests/runtime/bench_gl.c \
  -o "$OUT/radm_bench_gl" -lepoxy -lEGL -lpthread -lm

if [ "$#" -gt 0 ]; then
  SIZES=("$@")
else
  SIZES=(1024 2048 4096 8192 16384)
  # 32768: F alone is 4 GiB of GPU memory and the host needs about 6 GiB.
  mem_kb=$(awk '/MemAvailable/ {print $2}' /proc/meminfo 2>/dev/null || echo 0)
  gpu_mib=$(nvidia-smi --query-gpu=memory.free --format=csv,noheader,nounits 2>/dev/null | head -1 || echo 0)
  if [ "${mem_kb:-0}" -gt 16000000 ] && [ "${gpu_mib:-0}" -gt 8000 ]; then SIZES+=(32768); fi
fi

echo "# radm GL runtime vs classical GL solver ($(date -u +%Y-%m-%dT%H:%MZ), $(uname -n))"
if command -v nvidia-smi >/dev/null 2>&1; then
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | sed 's/^/# GPU: /'
fi
# The synthetic files name the rule of the GPU that samples them (NVIDIA
# when nvidia-smi answers, else Mesa), so the last column is the true
# GL-vs-CPU difference; DECODER=1..4 overrides.
if [ -z "${DECODER:-}" ]; then
  if command -v nvidia-smi >/dev/null 2>&1; then DECODER=2; else DECODER=4; fi
fi
exec "$OUT/radm_bench_gl" --frames "$FRAMES" --absent "$ABSENT" --decoder "$DECODER" "${SIZES[@]}"
