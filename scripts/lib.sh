# Shared by scripts/demo and scripts/test: install the Debian packages orilla builds with (when
# root and something is missing), then configure and build. Nothing is downloaded at build time.
set -euo pipefail
ORILLA_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ORILLA_BUILD=${ORILLA_BUILD:-$ORILLA_ROOT/build}
ORILLA_PACKAGES=(cmake make g++ pkg-config libeigen3-dev nlohmann-json3-dev libgtest-dev libgmock-dev
                 libbenchmark-dev libassimp-dev assimp-testmodels
                 # renderer: EGL + GL 4.3 (glvnd), Mesa's llvmpipe for machines without a GPU,
                 # Dear ImGui, stb, and FFmpeg's libraries for MP4 output
                 libegl-dev libopengl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libimgui-dev libstb-dev
                 libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
                 # interactive: a window (GLFW), HTTP for `orilla serve`, a font with Greek letters
                 # for the panel
                 libglfw3-dev libcpp-httplib-dev fonts-dejavu-core)
# Only the tests need these (scripts/test): Xvfb for the window's test, headless Chromium and
# Python for the served page's.
ORILLA_TEST_PACKAGES=(xvfb xauth chromium python3)

# orilla_install_packages [EXTRA_PACKAGE...]: ORILLA_PACKAGES and the extra ones.
orilla_install_packages() {
  local missing=()
  for p in "${ORILLA_PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "orilla: missing packages: ${missing[*]} (run as root, or: sudo apt-get install ${missing[*]})" >&2
    return 1
  fi
  echo "orilla: installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

orilla_build() {
  local jobs
  jobs=$(nproc 2>/dev/null || echo 2)
  cmake -S "$ORILLA_ROOT" -B "$ORILLA_BUILD" -DCMAKE_BUILD_TYPE=Release ${ORILLA_CMAKE_ARGS:-}
  cmake --build "$ORILLA_BUILD" -j"$jobs"
}
