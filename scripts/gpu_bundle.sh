#!/usr/bin/env bash
# Pack programs built on the development machine so that they run on a bare GPU node: one with the
# NVIDIA driver (CUDA, NVIDIA EGL) but none of the project's dependencies (no assimp, no GL
# dispatch libraries) and no package manager access.
#
# Usage (from the repository root, after `apt-get update` once on this machine):
#   scripts/gpu_bundle.sh BUNDLE PROGRAM...
#   e.g. scripts/gpu_bundle.sh build-gpu/bundle build-gpu/app/orilla build-gpu/tests/orilla_tests
#
# Writes
#   BUNDLE/bin/     the programs
#   BUNDLE/lib/     the shared libraries they load, except those every node has or that must come
#                   from its own driver (C/C++ runtime, dynamic loader, GL/EGL/glvnd, CUDA driver)
#   BUNDLE/gl/      the glvnd packages (libglvnd0, libegl1, libopengl0, libgl1, libglx0, libgles2),
#                   fetched with `apt-get download`
#   BUNDLE/env.sh   to source on the node (`. BUNDLE/env.sh`): unpacks BUNDLE/gl into / the first
#                   time, points glvnd at NVIDIA's EGL vendor file and puts BUNDLE/bin and
#                   BUNDLE/lib first on PATH and LD_LIBRARY_PATH.
# Running it again refreshes bin/, lib/ and env.sh and keeps the downloaded packages.
set -euo pipefail

usage() {
    echo "usage: $0 BUNDLE PROGRAM..." >&2
    exit 2
}
[[ $# -ge 2 ]] || usage
bundle=$1
shift

# Libraries not to ship: the node provides them (glibc, the C++ runtime, the loader), the glvnd
# packages below provide them, or they belong to the node's driver.
system_libs='^(linux-vdso|ld-linux|libc\.so|libm\.so|libdl\.so|librt\.so|libpthread\.so|libstdc\+\+|libgcc_s|libGL|libEGL|libOpenGL|libGLX|libGLdispatch|libGLES|libcuda\.so|libnvidia)'
glvnd_packages=(libglvnd0 libegl1 libopengl0 libgl1 libglx0 libgles2)

mkdir -p "$bundle/bin" "$bundle/lib" "$bundle/gl"

for program in "$@"; do
    [[ -f $program && -x $program ]] || { echo "not an executable file: $program" >&2; exit 1; }
    cp -f "$program" "$bundle/bin/"
    # ldd lines look like "libfoo.so.1 => /path/libfoo.so.1 (0x...)"; the loader and the vDSO
    # have no "=>" and are skipped with the system libraries.
    while read -r name arrow path _; do
        [[ $arrow == "=>" ]] || continue
        [[ $name =~ $system_libs ]] && continue
        if [[ $path == "not" || ! -f $path ]]; then
            echo "$program: $name not found (ldd)" >&2
            exit 1
        fi
        cp -fL "$path" "$bundle/lib/$name"  # -L: the real file, under the name the program asks for
    done < <(ldd "$program")
done

if ! compgen -G "$bundle/gl/*.deb" >/dev/null; then
    if ! (cd "$bundle/gl" && apt-get download "${glvnd_packages[@]}" >/dev/null 2>&1); then
        echo "could not download the glvnd packages (${glvnd_packages[*]}): run 'apt-get update' first" >&2
        exit 1
    fi
fi

cat >"$bundle/env.sh" <<'ENV'
# Source on the GPU node: . BUNDLE/env.sh   (written by scripts/gpu_bundle.sh)
# Unpacks the bundled glvnd packages into / once (needs root), selects NVIDIA's EGL vendor file and
# puts the bundle's programs and libraries first on the paths.
_orilla_bundle=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if ! ldconfig -p 2>/dev/null | grep 'libOpenGL\.so\.0' >/dev/null; then
    for _orilla_deb in "$_orilla_bundle"/gl/*.deb; do
        dpkg -x "$_orilla_deb" /
    done
    ldconfig
    unset _orilla_deb
fi
if [ -f /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json ]; then
    export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
fi
export LD_LIBRARY_PATH="$_orilla_bundle/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$_orilla_bundle/bin:$PATH"
unset _orilla_bundle
ENV

programs=$(find "$bundle/bin" -type f | wc -l)
libraries=$(find "$bundle/lib" -type f | wc -l)
echo "bundle: $(du -sh "$bundle" | cut -f1) in $bundle ($programs programs, $libraries libraries)"
