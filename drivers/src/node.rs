//! Opening a ROS 2 node on a DDS domain: the one place every driver (team transport, Baxter,
//! cameras, speech, bags) gets its participant, context and node.

use std::net::IpAddr;
use std::path::{Path, PathBuf};

use ros2_client::{Context, Node, NodeName, NodeOptions};

use crate::DriverError;

/// How to reach the ROS graph (the same fields as the team transport).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosLink {
    pub domain_id: u16,
    pub only_networks: Vec<IpAddr>,
    /// ROS node name (letters, digits, `_`).
    pub node_name: String,
    /// DDS Security: a directory with this participant's files under the ROS 2 (SROS2)
    /// names, see [`SECURITY_FILES`]. `None`: plain DDS.
    pub security: Option<PathBuf>,
}

/// The files a security directory holds (the names rmw uses for an SROS2 enclave): identity
/// CA certificate, this participant's certificate and unencrypted private key (PEM), the
/// permissions CA certificate, and the governance and permissions documents signed by the
/// permissions CA (S/MIME).
pub const SECURITY_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// Whether this build can do DDS Security (the `security` cargo feature).
pub const SECURITY_BUILT_IN: bool = cfg!(feature = "security");

/// Every security file is there and readable; the error names the first that is not.
pub fn check_security_dir(dir: &Path) -> Result<(), DriverError> {
    for f in SECURITY_FILES {
        let p = dir.join(f);
        std::fs::File::open(&p).map_err(|e| DriverError::Config {
            what: format!("security file {}: {e}", p.display()),
        })?;
    }
    Ok(())
}

#[cfg(feature = "security")]
fn with_security(
    b: rustdds::DomainParticipantBuilder,
    dir: &Path,
) -> Result<rustdds::DomainParticipantBuilder, DriverError> {
    check_security_dir(dir)?;
    // Keys are unencrypted PEM (RustDDS does not decrypt identity keys yet), so no password.
    Ok(b.builtin_security(
        rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new()),
    ))
}

#[cfg(not(feature = "security"))]
fn with_security(
    _b: rustdds::DomainParticipantBuilder,
    dir: &Path,
) -> Result<rustdds::DomainParticipantBuilder, DriverError> {
    Err(DriverError::Config {
        what: format!(
            "--security {}: this build has no DDS Security (build teamtree-drivers with the cargo feature `security`)",
            dir.display()
        ),
    })
}

/// A participant (restricted to `only_networks` when given), its context, and a node named
/// `/teamtree/<node_name>` without rosout or parameter services.
pub(crate) fn open_node(link: &RosLink) -> Result<(Context, Node), DriverError> {
    if link.domain_id > 232 {
        return Err(DriverError::Config {
            what: format!("domain id {} is above 232", link.domain_id),
        });
    }
    let mut b = rustdds::DomainParticipantBuilder::new(link.domain_id);
    if !link.only_networks.is_empty() {
        b = b.with_only_networks(link.only_networks.iter().copied());
    }
    if let Some(dir) = &link.security {
        b = with_security(b, dir)?;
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
