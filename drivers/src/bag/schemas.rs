//! The message types bags, cameras and speech need beyond the crate's built-in registry:
//! sensor_msgs/Image, CameraInfo, RegionOfInterest, std_msgs/String and sound_play/SoundRequest
//! (definitions in `drivers/msg/`, embedded at compile time).

use crate::msg::{parse_msg, MsgRegistry};
use crate::DriverError;

/// The extra definitions, as `(pkg/Type, text)`.
pub const SENSOR_TYPES: &[(&str, &str)] = &[
    (
        "sensor_msgs/Image",
        include_str!("../../msg/sensor_msgs/msg/Image.msg"),
    ),
    (
        "sensor_msgs/RegionOfInterest",
        include_str!("../../msg/sensor_msgs/msg/RegionOfInterest.msg"),
    ),
    (
        "sensor_msgs/CameraInfo",
        include_str!("../../msg/sensor_msgs/msg/CameraInfo.msg"),
    ),
    (
        "std_msgs/String",
        include_str!("../../msg/std_msgs/msg/String.msg"),
    ),
    (
        "sound_play/SoundRequest",
        include_str!("../../msg/sound_play/msg/SoundRequest.msg"),
    ),
];

/// [`MsgRegistry::builtin`] plus [`SENSOR_TYPES`] (types already present are kept as they are).
pub fn full_registry() -> Result<MsgRegistry, DriverError> {
    let mut reg = MsgRegistry::builtin()?;
    for (name, text) in SENSOR_TYPES {
        if reg.get(name).is_none() {
            reg.add(parse_msg(
                name,
                text,
                &format!("msg/{}.msg", name.replace('/', "/msg/")),
            )?);
        }
    }
    reg.check()?;
    Ok(reg)
}

/// `pkg::msg::dds_::Type_` (the DDS type name) -> `pkg/Type`; `None` if it is not that form.
pub fn ros_type_from_dds(dds: &str) -> Option<String> {
    let (pkg, rest) = dds.split_once("::msg::dds_::")?;
    let ty = rest.strip_suffix('_')?;
    (!pkg.is_empty() && !ty.is_empty() && !ty.contains("::")).then(|| format!("{pkg}/{ty}"))
}

/// `pkg/Type` -> `(pkg, Type)`.
pub fn split_type(name: &str) -> Result<(&str, &str), DriverError> {
    name.split_once('/')
        .filter(|(p, t)| !p.is_empty() && !t.is_empty() && !t.contains('/'))
        .ok_or_else(|| DriverError::Config {
            what: format!("message type '{name}' is not pkg/Type"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_registry_resolves_camera_info_and_sound_request() {
        let reg = full_registry().expect("registry");
        let text = reg.schema_text("sensor_msgs/CameraInfo").expect("schema");
        for nested in [
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
            "MSG: sensor_msgs/RegionOfInterest",
        ] {
            assert_eq!(text.matches(nested).count(), 1, "{nested}");
        }
        let sr = reg.get("sound_play/SoundRequest").expect("SoundRequest");
        let say = sr.constants.iter().find(|c| c.name == "SAY").expect("SAY");
        assert_eq!(say.value, "-3");
        let names: Vec<_> = sr.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["sound", "command", "volume", "arg", "arg2"]);
    }

    #[test]
    fn dds_type_names_map_back() {
        assert_eq!(
            ros_type_from_dds("sensor_msgs::msg::dds_::Image_").as_deref(),
            Some("sensor_msgs/Image")
        );
        assert_eq!(ros_type_from_dds("sensor_msgs::Image"), None);
        assert_eq!(ros_type_from_dds("a::msg::dds_::_"), None);
        assert!(split_type("a/b/c").is_err());
        assert_eq!(split_type("a/B").expect("ok"), ("a", "B"));
    }
}
