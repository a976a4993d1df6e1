//! Opening a ROS 2 node on a DDS domain: the one place every driver (team transport, Baxter,
//! cameras, speech, bags) gets its participant, context and node.

use std::net::IpAddr;

use ros2_client::{Context, Node, NodeName, NodeOptions};

use crate::DriverError;

/// How to reach the ROS graph (the same fields as the team transport).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosLink {
    pub domain_id: u16,
    pub only_networks: Vec<IpAddr>,
    /// ROS node name (letters, digits, `_`).
    pub node_name: String,
}

/// A participant (restricted to `only_networks` when given), its context, and a node named
/// `/teamtree/<node_name>` without rosout or parameter services.
pub(crate) fn open_node(link: &RosLink) -> Result<(Context, Node), DriverError> {
    if link.domain_id > 232 {
        return Err(DriverError::Config {
            what: format!("domain id {} is above 232", link.domain_id),
        });
    }
    let mut b = ros2_client::dds::rustdds::DomainParticipantBuilder::new(link.domain_id);
    if !link.only_networks.is_empty() {
        b = b.with_only_networks(link.only_networks.iter().copied());
    }
    let participant = b.build().map_err(|e| DriverError::Dds {
        what: "creating the participant".into(),
        reason: format!("{e:?}"),
    })?;
    let context = Context::from_domain_participant(participant).map_err(|e| DriverError::Dds {
        what: "creating the context".into(),
        reason: e.to_string(),
    })?;
    let name = NodeName::new("/teamtree", &link.node_name).map_err(|e| DriverError::Config {
        what: format!("node name '{}': {e}", link.node_name),
    })?;
    let node = context
        .new_node(
            name,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(|e| DriverError::Dds {
            what: "creating the node".into(),
            reason: format!("{e:?}"),
        })?;
    Ok((context, node))
}
