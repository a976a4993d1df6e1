#!/usr/bin/env bash
# Make the MuJoCo that pip installs linkable by mujoco-rs, with no environment variable:
#   1. pip install mujoco==3.17.0 (the exact version mujoco-rs 7.0.0 binds; pin both together);
#   2. a folder of symlinks, libmujoco.so and libmujoco.so.3.17.0 -> the pip wheel's library;
#   3. a pkg-config file `mujoco.pc` (Version 3.17.0), which mujoco-rs's build script probes
#      when MUJOCO_DYNAMIC_LINK_DIR is unset, with an rpath to the folder;
#   4. the folder in the dynamic loader's path (ld.so.conf.d + ldconfig), so every binary and
#      test that links MuJoCo finds it at run time whatever crate builds it.
# Run as root (scripts/setup does). Idempotent. Prints the folder on its last line, which also
# works as MUJOCO_DYNAMIC_LINK_DIR for a build that cannot use pkg-config.
set -euo pipefail

VERSION=3.17.0
LINK_DIR=${MUJOCO_LINK_DIR:-/usr/local/lib/mujoco-$VERSION}
PC_DIR=${MUJOCO_PC_DIR:-/usr/local/lib/pkgconfig}
PYTHON=${PYTHON:-python3}

have=$("$PYTHON" -c "import mujoco;print(mujoco.__version__)" 2>/dev/null || true)
if [ "$have" != "$VERSION" ]; then
    "$PYTHON" -m pip install --quiet "mujoco==$VERSION"
fi
pkg_dir=$("$PYTHON" -c "import mujoco,os;print(os.path.dirname(mujoco.__file__))")
lib="$pkg_dir/libmujoco.so.$VERSION"
if [ ! -f "$lib" ]; then
    echo "setup-mujoco: $lib not found (pip mujoco $VERSION should ship it)" >&2
    exit 1
fi

mkdir -p "$LINK_DIR" "$PC_DIR"
ln -sfn "$lib" "$LINK_DIR/libmujoco.so.$VERSION"
ln -sfn "libmujoco.so.$VERSION" "$LINK_DIR/libmujoco.so"

cat > "$PC_DIR/mujoco.pc" <<PC
# Written by sim-backend/mujoco/scripts/setup-mujoco.sh: the pip wheel's MuJoCo.
libdir=$LINK_DIR
includedir=$pkg_dir/include

Name: mujoco
Description: MuJoCo physics (from pip mujoco==$VERSION)
Version: $VERSION
Libs: -L\${libdir} -lmujoco -Wl,-rpath,\${libdir}
Cflags: -I\${includedir}
PC

if [ -w /etc/ld.so.conf.d ]; then
    echo "$LINK_DIR" > /etc/ld.so.conf.d/teamtree-mujoco.conf
    ldconfig
else
    echo "setup-mujoco: cannot write /etc/ld.so.conf.d; set LD_LIBRARY_PATH=$LINK_DIR to run" >&2
fi
echo "$LINK_DIR"
