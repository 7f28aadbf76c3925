#!/usr/bin/env bash
# Installs everything the build and the tests need on Debian 12, and the npm
# packages the tests use into tools/node/node_modules (never globally).
# Idempotent; fast when everything is present; runs as root with no stdin.
set -euo pipefail
cd "$(dirname "$0")/.."

DEBIAN_PACKAGES=(
  build-essential cmake pkg-config git ca-certificates
  clang libclang-rt-14-dev          # libFuzzer and the sanitizer runtimes
  libtinygltf-dev nlohmann-json3-dev libstb-dev
  libdraco-dev
  libmeshoptimizer-dev              # EXT_meshopt_compression (gltfpack, gltf-transform meshopt)
  libopenimageio-dev openimageio-tools libopenexr-dev
  libembree-dev
  libopenblas-dev
  libsquish-dev
  libopenmpi-dev openmpi-bin libscalapack-openmpi-dev  # radm-mpi: the distributed bake
  libgl-dev libegl-dev              # GL/glcorearb.h, EGL/egl.h (+ GLVND libGL, libEGL)
  libegl-mesa0 libglx-mesa0 libgl1-mesa-dri  # Mesa: llvmpipe behind EGL and GLX
  libepoxy-dev libglfw3-dev
  xvfb xauth
  assimp-testmodels                 # real (and broken) glTF files for import tests
  gltfpack                          # meshopt-compressed copies of them (tests/gltf)
  python3                           # the reference decoder from the spec
  strace                            # kills a re-bake at each rename (tests/bake_cli, case files)
  clang-format-14                   # tests/format: the sources as clang-format 14 writes them
  chromium                          # tests/web: the web viewer in headless Chromium (WebGL 2 by SwiftShader)
)

missing=()
for p in "${DEBIAN_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# Node.js and npm: any working pair is fine (Debian's nodejs + npm otherwise).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q </dev/null
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
else
  echo "setup: all Debian packages present" >&2
fi

# npm packages for the tests (gltf-validator, @gltf-transform/cli, ajv, three and
# playwright-core for tests/web and examples/web), pinned by
# tools/node/package-lock.json, installed into the project folder.
if [ ! -d tools/node/node_modules/gltf-validator ] || \
   [ tools/node/package-lock.json -nt tools/node/node_modules/.package-lock.json ]; then
  echo "setup: npm packages into tools/node/node_modules" >&2
  (cd tools/node && npm ci --no-audit --no-fund --loglevel=error </dev/null)
else
  echo "setup: npm packages present" >&2
fi
# The glTF-Transform extension package beside the RADM_radiosity_transfer spec resolves
# @gltf-transform/* (its peer dependencies) from tools/node's install through a node_modules
# link (git-ignored; node resolves a module's imports from its real path, so only a folder
# above or inside the package would do): its tests and the README's gltf-transform line use it.
gt=formats/gltf/extension/RADM_radiosity_transfer/gltf-transform
if [ -L "$gt/node_modules" ] || [ ! -e "$gt/node_modules" ]; then
  ln -sfn ../../../../../tools/node/node_modules "$gt/node_modules"
else
  echo "setup: $gt/node_modules is not the link to tools/node/node_modules; left as it is" >&2
fi
# Every pinned package must run on this node (Debian 12's is 18.20.4).
node tools/node/check-engines.cjs "$(node --version | sed 's/^v//')" >&2 || {
  echo "setup: an npm package in tools/node/package-lock.json does not run on node $(node --version)" >&2
  exit 1
}
