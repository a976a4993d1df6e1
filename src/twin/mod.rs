//! The MuJoCo twin on the wire: [`body`] puts the twin's Baxter behind the emulator's robot
//! protocol, [`serve`] runs it on DDS for `teamtree twin serve`, [`people`] are the
//! scenario's simulated people acting and answering on it.

pub mod body;
pub mod error;
pub mod people;
pub mod serve;

pub use body::MujocoBody;
pub use error::ServeError;
pub use serve::{
    build_with, frames_of, kinect_topics, serve, world_file, CameraServe, Placement, ServeFiles,
    ServeReport, BAXTER_CAMERAS,
};
