//! The Baxter SDK messages the driver and the emulator exchange, as serde structs with fields in
//! `.msg` order (ros2-client serialises them to the same CDR bytes as rmw). The definitions are
//! in `drivers/msg/baxter_core_msgs/msg/` (BSD-3-Clause, Rethink Robotics); [`registry`] adds
//! them to the crate's message registry so the definition-driven codec can read them too.

use serde::{Deserialize, Serialize};

use crate::msg::{parse_msg, MsgRegistry};
use crate::types::Time;
use crate::DriverError;

/// std_msgs/Bool (the `/robot/set_super_enable` command).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bool {
    pub data: bool,
}

/// std_msgs/Empty (`/robot/set_super_reset`, `/robot/set_super_stop`). ROS 2 gives an empty
/// message one placeholder byte, so its CDR is one byte like rosidl's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Empty {
    pub structure_needs_at_least_one_member: u8,
}

/// std_msgs/Float64 (`/robot/limb/<side>/set_speed_ratio`, `.../joint_command_timeout`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}

/// std_msgs/UInt16 (`/robot/joint_state_publish_rate`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UInt16 {
    pub data: u16,
}

/// baxter_core_msgs/AssemblyState (`/robot/state`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AssemblyState {
    pub ready: bool,
    pub enabled: bool,
    /// E-stop asserted.
    pub stopped: bool,
    pub error: bool,
    pub estop_button: u8,
    pub estop_source: u8,
}

impl AssemblyState {
    pub const ESTOP_BUTTON_UNPRESSED: u8 = 0;
    pub const ESTOP_BUTTON_PRESSED: u8 = 1;
    pub const ESTOP_SOURCE_NONE: u8 = 0;
    pub const ESTOP_SOURCE_USER: u8 = 1;

    /// The button was pressed and is now released, but the robot stays stopped until reset.
    pub const ESTOP_BUTTON_RELEASED: u8 = 3;
    pub const ESTOP_SOURCE_UNKNOWN: u8 = 2;
    pub const ESTOP_SOURCE_FAULT: u8 = 3;
    pub const ESTOP_SOURCE_BRAIN: u8 = 4;

    /// `Err(reason)` when the arms may not move: stopped, in error, or not enabled.
    pub fn usable(&self) -> Result<(), String> {
        if self.stopped {
            Err(self.stop_reason())
        } else if self.error {
            Err("the robot reports an error".into())
        } else if !self.enabled {
            Err("the robot is not enabled".into())
        } else {
            Ok(())
        }
    }

    /// Whether the e-stop button is held down (a reset cannot clear it).
    pub fn button_pressed(&self) -> bool {
        self.stopped && self.estop_button == Self::ESTOP_BUTTON_PRESSED
    }

    /// What a stopped robot needs, in words.
    fn stop_reason(&self) -> String {
        let source = match self.estop_source {
            Self::ESTOP_SOURCE_USER => "the e-stop button",
            Self::ESTOP_SOURCE_FAULT => "a joint fault",
            Self::ESTOP_SOURCE_BRAIN => "a lapse of the brain heartbeat",
            Self::ESTOP_SOURCE_NONE => "a software stop",
            _ => "an unknown source",
        };
        if self.button_pressed() {
            format!("e-stop asserted (button pressed, source: {source}); release it, then reset")
        } else {
            format!("e-stop released, reset needed (stopped by {source})")
        }
    }
}

/// baxter_core_msgs/EndEffectorCommand (`/robot/end_effector/<side>_gripper/command`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EndEffectorCommand {
    pub id: u32,
    pub command: String,
    /// JSON arguments.
    pub args: String,
    pub sender: String,
    pub sequence: u32,
}

impl EndEffectorCommand {
    pub const CMD_NO_OP: &'static str = "no_op";
    pub const CMD_CONFIGURE: &'static str = "configure";
    pub const CMD_RESET: &'static str = "reset";
    pub const CMD_CLEAR_CALIBRATION: &'static str = "clear_calibration";
    pub const CMD_CALIBRATE: &'static str = "calibrate";
    pub const CMD_GRIP: &'static str = "grip";
    pub const CMD_RELEASE: &'static str = "release";
    pub const CMD_GO: &'static str = "go";
    pub const CMD_STOP: &'static str = "stop";
}

/// baxter_core_msgs/EndEffectorState (`/robot/end_effector/<side>_gripper/state`). The `u8`
/// fields are tristate: 0 false, 1 true, 2 unknown.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EndEffectorState {
    pub timestamp: Time,
    pub id: u32,
    pub enabled: u8,
    pub calibrated: u8,
    pub ready: u8,
    pub moving: u8,
    pub gripping: u8,
    pub missed: u8,
    pub error: u8,
    pub reverse: u8,
    /// Percent of the maximum opening: 0 closed, 100 open.
    pub position: f32,
    /// Percent of the maximum force.
    pub force: f32,
    /// JSON: other state.
    pub state: String,
    pub command: String,
    pub command_sender: String,
    pub command_sequence: u32,
}

impl EndEffectorState {
    pub const STATE_FALSE: u8 = 0;
    pub const STATE_TRUE: u8 = 1;
    pub const STATE_UNKNOWN: u8 = 2;
}

/// The `.msg` files of the Baxter types above (the std_msgs ones are in the builtin registry).
pub const DEFINITIONS: &[(&str, &str)] = &[
    (
        "baxter_core_msgs/AssemblyState",
        include_str!("../../msg/baxter_core_msgs/msg/AssemblyState.msg"),
    ),
    (
        "baxter_core_msgs/EndEffectorCommand",
        include_str!("../../msg/baxter_core_msgs/msg/EndEffectorCommand.msg"),
    ),
    (
        "baxter_core_msgs/EndEffectorState",
        include_str!("../../msg/baxter_core_msgs/msg/EndEffectorState.msg"),
    ),
];

/// The crate's builtin registry plus the Baxter types above.
pub fn registry() -> Result<MsgRegistry, DriverError> {
    let mut reg = MsgRegistry::builtin()?;
    for (name, text) in DEFINITIONS {
        reg.add(parse_msg(name, text, name)?);
    }
    reg.check()?;
    Ok(reg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(reg: &MsgRegistry, name: &str) -> Vec<String> {
        reg.get(name)
            .map(|d| d.fields.iter().map(|f| f.name.clone()).collect())
            .unwrap_or_default()
    }

    /// serde writes struct fields in declaration order, so the structs must list the
    /// definitions' fields in the same order for the CDR bytes to match.
    #[test]
    fn structs_follow_the_msg_field_order() {
        let reg = registry().expect("definitions parse");
        assert_eq!(
            fields(&reg, "baxter_core_msgs/AssemblyState"),
            [
                "ready",
                "enabled",
                "stopped",
                "error",
                "estop_button",
                "estop_source"
            ]
        );
        assert_eq!(
            fields(&reg, "baxter_core_msgs/EndEffectorCommand"),
            ["id", "command", "args", "sender", "sequence"]
        );
        assert_eq!(
            fields(&reg, "baxter_core_msgs/EndEffectorState"),
            [
                "timestamp",
                "id",
                "enabled",
                "calibrated",
                "ready",
                "moving",
                "gripping",
                "missed",
                "error",
                "reverse",
                "position",
                "force",
                "state",
                "command",
                "command_sender",
                "command_sequence"
            ]
        );
    }

    #[test]
    fn assembly_state_usable_names_the_reason() {
        let ok = AssemblyState {
            ready: true,
            enabled: true,
            ..Default::default()
        };
        assert_eq!(ok.usable(), Ok(()));
        let stopped = AssemblyState {
            stopped: true,
            estop_button: AssemblyState::ESTOP_BUTTON_PRESSED,
            estop_source: AssemblyState::ESTOP_SOURCE_USER,
            ..ok
        };
        assert_eq!(
            stopped.usable(),
            Err("e-stop asserted (button pressed, source: the e-stop button); release it, then reset".to_string())
        );
        let released = AssemblyState {
            estop_button: AssemblyState::ESTOP_BUTTON_RELEASED,
            ..stopped
        };
        assert!(!released.button_pressed());
        assert_eq!(
            released.usable(),
            Err("e-stop released, reset needed (stopped by the e-stop button)".to_string())
        );
        let off = AssemblyState {
            enabled: false,
            ..ok
        };
        assert_eq!(off.usable(), Err("the robot is not enabled".to_string()));
    }
}
