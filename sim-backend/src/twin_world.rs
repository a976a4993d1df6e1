//! [`TwinWorld`]: the twin's truth behind the HAL [`World`]: object poses and people's hands
//! as the simulation has them, in the table frame, stamped with the twin's clock.

use std::sync::{Arc, Mutex};

use teamtree_hal::{Clock, HalError, Observed, Pose, World};

use crate::Twin;

pub struct TwinWorld {
    twin: Arc<dyn Twin>,
    hands: Mutex<Vec<String>>,
}

impl TwinWorld {
    pub fn new(twin: Arc<dyn Twin>) -> TwinWorld {
        TwinWorld {
            twin,
            hands: Mutex::new(Vec::new()),
        }
    }

    /// Report the hand `name` (added to the twin with [`Twin::add_hand`]) among the hands.
    pub fn watch_hand(&self, name: &str) {
        let mut h = self.hands.lock().unwrap_or_else(|p| p.into_inner());
        if !h.iter().any(|n| n == name) {
            h.push(name.to_string());
        }
    }
}

fn device(e: crate::TwinError) -> HalError {
    HalError::Device {
        device: "twin".into(),
        reason: e.to_string(),
    }
}

impl World for TwinWorld {
    fn frame(&self) -> &str {
        "table"
    }
    fn base_from_world(&self) -> Pose {
        Pose::translation(self.twin.table_origin())
    }
    fn objects(&self) -> Result<Vec<Observed>, HalError> {
        let stamp = self.twin.clock().now();
        Ok(self
            .twin
            .objects()
            .into_iter()
            .map(|(name, position)| Observed {
                name,
                frame: "table".into(),
                position,
                stamp,
            })
            .collect())
    }
    fn object(&self, name: &str) -> Result<Observed, HalError> {
        let position = self.twin.object(name).map_err(device)?;
        Ok(Observed {
            name: name.to_string(),
            frame: "table".into(),
            position,
            stamp: self.twin.clock().now(),
        })
    }
    fn hands(&self) -> Result<Vec<Observed>, HalError> {
        let stamp = self.twin.clock().now();
        let names = self.hands.lock().unwrap_or_else(|p| p.into_inner()).clone();
        names
            .into_iter()
            .map(|name| {
                let position = self.twin.hand(&name).map_err(device)?.position;
                Ok(Observed {
                    name,
                    frame: "table".into(),
                    position,
                    stamp,
                })
            })
            .collect()
    }
}
