//! Wire types of the cambrain service.
//!
//! Not yet written: the distributed evolution (coordinator, workers, their
//! messages over zenoh) is the next piece of work. This crate will hold the
//! versioned serde + postcard messages and the key-expression builders, and
//! nothing that speaks zenoh or tokio. Until then it is empty on purpose.
