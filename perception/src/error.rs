use teamtree_hal::{ColorEncoding, HalError};

/// Everything perception can fail on.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    #[error("OpenCV failed in {stage}: {source}")]
    OpenCv {
        stage: &'static str,
        #[source]
        source: opencv::Error,
    },
    #[error("frame '{frame_id}': encoding {encoding:?} has no color; need bgr8, rgb8 or bgra8")]
    UnsupportedEncoding {
        frame_id: String,
        encoding: ColorEncoding,
    },
    #[error(transparent)]
    BadFrame(#[from] HalError),
    #[error("perception config: {field}: {reason}")]
    BadConfig { field: String, reason: String },
    #[error("frame '{frame_id}': {reason}")]
    DepthMismatch { frame_id: String, reason: String },
    #[error("camera '{camera}' sees {seen} of the board's {of} markers, needs {needed}: bring the board into view, closer, or better lit")]
    BoardNotSeen {
        camera: String,
        seen: usize,
        needed: usize,
        of: usize,
    },
    #[error("unknown object '{object}'")]
    UnknownObject { object: String },
}

/// Attach the stage name to an OpenCV error.
pub(crate) trait Stage<T> {
    fn at(self, stage: &'static str) -> Result<T, PerceptionError>;
}

impl<T> Stage<T> for Result<T, opencv::Error> {
    fn at(self, stage: &'static str) -> Result<T, PerceptionError> {
        self.map_err(|source| PerceptionError::OpenCv { stage, source })
    }
}
