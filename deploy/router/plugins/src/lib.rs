//! Nothing of its own: this package exists so that `cargo build -p
//! zenoh-plugin-rest -p zenoh-plugin-storage-manager` in this workspace
//! builds the two zenohd plugins at the pinned versions (see `install.sh`).
