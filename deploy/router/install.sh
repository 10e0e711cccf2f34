#!/usr/bin/env bash
# Installs the standalone zenoh router of a cambrain cluster: zenohd 1.10.2
# and its REST and storage-manager plugins, all built here by this machine's
# own Rust toolchain (zenohd loads only plugins built by the same rustc
# against the same zenoh version and features).
#
#   deploy/router/install.sh [PREFIX]      (default PREFIX: ~/.local/cambrain-router)
#
# Gives PREFIX/bin/zenohd and, beside it (zenohd looks for plugins in its
# own folder), libzenoh_plugin_rest.so and libzenoh_plugin_storage_manager.so.
# Start the router with the config of this folder (see deploy/README.md):
#
#   PREFIX/bin/zenohd -c deploy/router/zenohd.json5
#
# Takes about 17 minutes on 2 cores the first time; a second call with both
# already in place returns at once (set CAMBRAIN_ROUTER_REBUILD=1 to force).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
prefix=${1:-${HOME}/.local/cambrain-router}
mkdir -p "$prefix/bin"
prefix=$(cd "$prefix" && pwd)
version=1.10.2
plugins=(libzenoh_plugin_rest.so libzenoh_plugin_storage_manager.so)

have_all() {
    [ -x "$prefix/bin/zenohd" ] || return 1
    "$prefix/bin/zenohd" --version 2>/dev/null | grep -q "v$version" || return 1
    for p in "${plugins[@]}"; do [ -f "$prefix/bin/$p" ] || return 1; done
    # A plugin from another toolchain would be refused at load time.
    [ "$(cat "$prefix/bin/rustc-version" 2>/dev/null)" = "$(rustc --version)" ]
}

if [ "${CAMBRAIN_ROUTER_REBUILD:-0}" != 1 ] && have_all; then
    echo "zenohd $version and its plugins are already in $prefix"
    exit 0
fi

# One target folder for both builds: this workspace's Cargo.lock starts from
# zenohd 1.10.2's own, so most of what zenohd compiles the plugins reuse.
target=${CARGO_TARGET_DIR:-$here/target}
echo "installing zenohd $version into $prefix"
cargo install zenohd --version "=$version" --locked --root "$prefix" --target-dir "$target"

echo "building the REST and storage-manager plugins"
CARGO_TARGET_DIR=$target cargo build --release --locked --manifest-path "$here/Cargo.toml" \
    -p zenoh-plugin-rest -p zenoh-plugin-storage-manager
for p in "${plugins[@]}"; do
    install -m 0644 "$target/release/$p" "$prefix/bin/$p"
done
rustc --version >"$prefix/bin/rustc-version"
echo "done: $prefix/bin/zenohd and its plugins"
