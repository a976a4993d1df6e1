//! MCAP bags with ROS 2 schemas: [`BagWriter`] records (profile `ros2`, `cdr` messages,
//! `ros2msg` schemas), [`scan_file`] / [`read_bag`] read back, recovering files without a
//! summary or with damaged chunks, [`bag_info`] summarises, and [`dds`] records from and plays
//! back to live DDS topics (`teamtree bag record|info|play`).

pub mod bench;
pub mod dds;
mod info;
mod reader;
pub mod schemas;
mod writer;

use std::path::Path;

use crate::DriverError;

pub use info::{bag_info, registry_from_schema, BagInfo, ChannelSummary};
pub use reader::{
    read_bag, scan_bytes, scan_file, BagMessage, BagScan, ChannelInfo, SchemaInfo, MAGIC,
};
pub use schemas::full_registry;
pub use writer::{BagOptions, BagStats, BagWriter, PEER_STATE_TOPIC};

/// A bag file problem (I/O or MCAP), naming the file.
pub(crate) fn bag_error(path: &Path, what: String) -> DriverError {
    DriverError::Config {
        what: format!("bag '{}': {what}", path.display()),
    }
}
