#!/bin/sh
# Builds the skytables C library (static and shared, the runtime crate with
# its `capi` feature) and installs it under PREFIX with its header and a
# pkg-config file, so C and C++ builds find it the usual way:
#
#   scripts/install-c-library.sh "$HOME/.local"
#   export PKG_CONFIG_PATH="$HOME/.local/lib/pkgconfig"
#   cc app.c $(pkg-config --cflags --libs skytables)          # shared
#   cc app.c $(pkg-config --cflags --libs skytables-static)   # static
#
# Installs PREFIX/include/skytables.h, PREFIX/lib/libskytables.a,
# PREFIX/lib/libskytables.so.0 (its soname) with the libskytables.so link,
# and PREFIX/lib/pkgconfig/skytables.pc and skytables-static.pc.
# Needs cargo (the workspace's toolchain); builds with --locked into
# target/c-library (or $CARGO_TARGET_DIR/c-library).
set -eu
if [ $# -ne 1 ]; then
    echo "usage: $0 PREFIX" >&2
    exit 1
fi
prefix=$1
root=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$root/target}/c-library
version=$(sed -n 's/^version = "\(.*\)"/\1/p' "$root/Cargo.toml" | head -n 1)
cargo=${CARGO:-cargo}

"$cargo" rustc --release --locked --quiet \
    --manifest-path "$root/runtime/Cargo.toml" --features capi \
    --crate-type staticlib,cdylib --target-dir "$target" \
    -- -C link-arg=-Wl,-soname,libskytables.so.0

built=$target/release
mkdir -p "$prefix/include" "$prefix/lib/pkgconfig"
cp "$root/runtime/include/skytables.h" "$prefix/include/skytables.h"
cp "$built/libskytables_runtime.a" "$prefix/lib/libskytables.a"
cp "$built/libskytables_runtime.so" "$prefix/lib/libskytables.so.0"
ln -sf libskytables.so.0 "$prefix/lib/libskytables.so"
# The archive carries the standard library's objects with their debug
# info (22.8 MB); without it 14 MB. The shared library has none (0.7 MB).
strip=${STRIP:-strip}
if command -v "$strip" > /dev/null 2>&1; then
    "$strip" --strip-debug "$prefix/lib/libskytables.a"
fi
cat > "$prefix/lib/pkgconfig/skytables.pc" <<PC
prefix=$prefix
includedir=\${prefix}/include
libdir=\${prefix}/lib

Name: skytables
Description: Physically based sky, sun and aerial-perspective queries from baked tables
Version: $version
Cflags: -I\${includedir}
Libs: -L\${libdir} -lskytables
Libs.private: -lpthread -ldl -lm
PC
cat > "$prefix/lib/pkgconfig/skytables-static.pc" <<PC
prefix=$prefix
includedir=\${prefix}/include
libdir=\${prefix}/lib

Name: skytables-static
Description: skytables linked statically (the archive and the system libraries it needs)
Version: $version
Cflags: -I\${includedir}
Libs: \${libdir}/libskytables.a -lpthread -ldl -lm
PC
echo "installed skytables $version under $prefix (pkg-config: $prefix/lib/pkgconfig)"
