//! Where the services live and how big their buffers are, and the iceoryx2 `Config` built
//! from it.

use std::path::PathBuf;

use iceoryx2::config::Config;
use iceoryx2::prelude::{Path as IoxPath, SemanticString, ServiceName};
use shm_schema::{service_name, Service, DEFAULT_PREFIX};

use super::IpcSetupError;

/// Buffer sizes and client counts of the daemon's services. The daemon creates the services
/// with these; clients open whatever the daemon created.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IpcLimits {
    /// Estimate samples a client's subscriber buffers (oldest dropped first when it lags).
    pub estimate_buffer: usize,
    /// Raw snapshots a logger's subscriber buffers before the daemon discards new ones for
    /// it: the time a logger may stall without a gap is `raw_buffer / rate`.
    pub raw_buffer: usize,
    /// Estimate and stats subscribers (clients) at most.
    pub max_clients: usize,
    /// Raw subscribers (loggers) at most. Each costs `raw_buffer` samples of shared memory.
    pub max_loggers: usize,
    /// Commands the daemon's command subscriber buffers (it keeps the newest).
    pub command_buffer: usize,
}

impl Default for IpcLimits {
    fn default() -> Self {
        IpcLimits {
            // As deep as the raw buffer: a logger pairs every snapshot with its estimate even
            // when it lags (controllers take the newest and are not slowed by the depth).
            estimate_buffer: 4096,
            raw_buffer: 4096,
            max_clients: 16,
            max_loggers: 4,
            command_buffer: 8,
        }
    }
}

impl IpcLimits {
    /// Checks every limit is at least 1 and not absurdly large.
    pub fn validate(&self) -> Result<(), IpcSetupError> {
        let checks = [
            ("estimate_buffer", self.estimate_buffer, 1 << 16),
            ("raw_buffer", self.raw_buffer, 1 << 20),
            ("max_clients", self.max_clients, 1024),
            ("max_loggers", self.max_loggers, 64),
            ("command_buffer", self.command_buffer, 1024),
        ];
        for (key, value, max) in checks {
            if value == 0 || value > max {
                return Err(IpcSetupError::InvalidLimit {
                    key,
                    reason: format!("{value} is outside 1..={max}"),
                });
            }
        }
        Ok(())
    }
}

/// Where the daemon's services live: the service-name prefix and the iceoryx2 root path.
/// Daemon and clients must use the same values. Built into an iceoryx2 [`Config`] in code, so
/// no iceoryx2 config file is looked up (and no "No config file was loaded" warning appears);
/// tests isolate themselves with a unique prefix and root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IpcConfig {
    /// Service-name prefix, `stampd/<device>` ([`DEFAULT_PREFIX`] by default).
    pub prefix: String,
    /// iceoryx2 root path (its node and service directories), `None` for iceoryx2's default
    /// (`/tmp/iceoryx2/`).
    pub root: Option<PathBuf>,
    /// Buffer sizes and client counts.
    pub limits: IpcLimits,
}

impl Default for IpcConfig {
    fn default() -> Self {
        IpcConfig { prefix: DEFAULT_PREFIX.to_string(), root: None, limits: IpcLimits::default() }
    }
}

impl IpcConfig {
    /// The default limits under `prefix`, with iceoryx2's default root.
    pub fn with_prefix(prefix: &str) -> Self {
        IpcConfig { prefix: prefix.to_string(), ..IpcConfig::default() }
    }

    /// The iceoryx2 configuration: defaults, with the root path set.
    pub fn iceoryx_config(&self) -> Result<Config, IpcSetupError> {
        let mut config = Config::default();
        if let Some(root) = &self.root {
            config.global.set_root_path(&root_path(root)?);
        }
        Ok(config)
    }

    /// Checks what the daemon's start checks about these settings before it creates
    /// anything: the limits, the root path and every service's name (a prefix too long for
    /// iceoryx2 is refused here, not half-way through creating the services).
    pub fn validate(&self) -> Result<(), IpcSetupError> {
        self.limits.validate()?;
        self.iceoryx_config()?;
        for which in Service::ALL {
            self.iox_service_name(which)?;
        }
        Ok(())
    }

    /// The full name of one service.
    pub fn service_name(&self, which: Service) -> String {
        service_name(&self.prefix, which)
    }

    /// The iceoryx2 service name of one service.
    pub(crate) fn iox_service_name(&self, which: Service) -> Result<ServiceName, IpcSetupError> {
        let name = self.service_name(which);
        ServiceName::new(&name).map_err(|e| IpcSetupError::InvalidPrefix {
            prefix: self.prefix.clone(),
            reason: format!("`{name}` is not a valid iceoryx2 service name ({e:?})"),
        })
    }
}

/// Longest iceoryx2 root path, bytes with the trailing `/`. iceoryx2 builds file paths of
/// up to 255 bytes from it: `<root>nodes/<node id, up to 39 digits>/iox2_<40 hex>.service_tag`
/// is the root plus 103 bytes, and iceoryx2 panics on a longer one (measured with 0.10:
/// a 165-byte root panics while creating the first service). 150 leaves a small margin.
pub const MAX_ROOT_BYTES: usize = 150;

fn root_path(root: &std::path::Path) -> Result<IoxPath, IpcSetupError> {
    let invalid = |reason: &str| IpcSetupError::InvalidRoot {
        path: root.to_path_buf(),
        reason: reason.to_string(),
    };
    if !root.is_absolute() {
        return Err(invalid("it must be absolute"));
    }
    let text = root.to_str().ok_or_else(|| invalid("it is not UTF-8"))?;
    let mut text = text.to_string();
    if !text.ends_with('/') {
        text.push('/');
    }
    if text.len() > MAX_ROOT_BYTES {
        return Err(invalid(&format!(
            "it is {} bytes, longer than the {MAX_ROOT_BYTES} iceoryx2's file paths leave room for",
            text.len()
        )));
    }
    IoxPath::new(text.as_bytes()).map_err(|e| invalid(&format!("iceoryx2 refuses it ({e:?})")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_must_be_absolute_and_is_applied() {
        let mut c = IpcConfig::with_prefix("t/x");
        c.root = Some(PathBuf::from("relative/dir"));
        assert!(matches!(c.iceoryx_config(), Err(IpcSetupError::InvalidRoot { .. })));
        c.root = Some(PathBuf::from("/tmp/stampd-test-root"));
        let iox = c.iceoryx_config().unwrap();
        assert_eq!(iox.global.root_path().to_string(), "/tmp/stampd-test-root/");
        // iceoryx2 panics on a 165-byte root: refused here, with the reason.
        c.root = Some(PathBuf::from(format!("/tmp/{}", "r".repeat(159))));
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("165 bytes"), "{err}");
        c.root = Some(PathBuf::from(format!("/tmp/{}", "r".repeat(MAX_ROOT_BYTES - 6))));
        assert!(c.validate().is_ok());
    }

    #[test]
    fn limits_are_checked() {
        assert!(IpcLimits::default().validate().is_ok());
        let bad = IpcLimits { raw_buffer: 0, ..IpcLimits::default() };
        let err = bad.validate().unwrap_err().to_string();
        assert!(err.contains("raw_buffer"), "{err}");
    }

    #[test]
    fn bad_prefix_is_named() {
        let c = IpcConfig::with_prefix("");
        let name = c.iox_service_name(Service::Estimate);
        // "/estimate" is valid for iceoryx2; an overlong prefix is not.
        assert!(name.is_ok());
        let c = IpcConfig::with_prefix(&"x".repeat(300));
        let err = c.iox_service_name(Service::Estimate).unwrap_err();
        assert!(matches!(err, IpcSetupError::InvalidPrefix { .. }), "{err}");
    }
}
