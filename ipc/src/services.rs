//! The daemon's services and their quality-of-service settings, in one place so that the
//! daemon creates them and clients open them alike.

use core::fmt::Debug;
use std::path::PathBuf;

use iceoryx2::node::Node;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::prelude::{
    ipc, BackpressureStrategy, EventId, NodeBuilder, NodeName, SignalHandlingMode, ZeroCopySend,
};
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    self as publish_subscribe_builder, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use shm_schema::{Service, EVENT_NEW_ESTIMATE};

use super::{IpcConfig, IpcLimits, IpcSetupError};

/// The iceoryx2 service flavour: inter-process, single-threaded ports (no locks; the ports
/// are not `Send` and stay on the thread that created them).
pub(crate) type Ipc = ipc::Service;
/// A publish-subscribe service of `T`.
pub(crate) type PubSub<T> = publish_subscribe::PortFactory<Ipc, T, ()>;
/// An event service.
pub(crate) type Event = event::PortFactory<Ipc>;

/// The settings of one publish-subscribe service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Qos {
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub buffer: usize,
    pub history: usize,
    /// `true`: a full subscriber buffer drops its oldest sample. `false`: the daemon's
    /// publisher discards the new sample for that subscriber (never blocks).
    pub safe_overflow: bool,
}

impl Qos {
    /// The settings of `which`; the two events ([`Service::EstimateEvent`],
    /// [`Service::ControllerEvent`]) are not covered here.
    pub(crate) fn of(which: Service, limits: &IpcLimits) -> Qos {
        match which {
            // Every client but the controller, from the daemon's relay: a lagging one loses
            // its oldest (a gap in `sequence`).
            Service::Estimate => Qos {
                max_publishers: 1,
                max_subscribers: limits.max_clients,
                buffer: limits.estimate_buffer,
                history: 1,
                safe_overflow: true,
            },
            // Loggers want everything in order: a lagging logger loses the newest samples
            // (a gap in `sequence`) and keeps the contiguous run it already has.
            Service::Raw => Qos {
                max_publishers: 1,
                max_subscribers: limits.max_loggers,
                buffer: limits.raw_buffer,
                history: 0,
                safe_overflow: false,
            },
            Service::Stats => Qos {
                max_publishers: 1,
                max_subscribers: limits.max_clients,
                buffer: 4,
                history: 1,
                safe_overflow: true,
            },
            // The servo loop's own estimates: the controller (queue of
            // `CONTROLLER_ESTIMATE_BUFFER`, it answers the newest), the daemon's relay (the
            // service's full buffer: it republishes every one), the loggers (which the loop
            // serves raw snapshots anyway: each pairs a snapshot with its estimate, which must
            // not come later than the snapshot), and a spare for a controller that died and is
            // not cleaned up yet. History 1: a new controller gets the newest at once.
            Service::ControllerEstimate => Qos {
                max_publishers: 1,
                max_subscribers: 3 + limits.max_loggers,
                buffer: limits.estimate_buffer,
                history: 1,
                safe_overflow: true,
            },
            // Published once; history 1 gives it to every client that connects later. Two
            // publishers, the servo loop's (for the controller, which it serves) and the
            // relay's (for the other clients): each hands the units to a new subscriber right
            // after the estimate it sends, before it signals.
            Service::Units => Qos {
                max_publishers: 2,
                max_subscribers: limits.max_clients + limits.max_loggers,
                buffer: 1,
                history: 1,
                safe_overflow: true,
            },
            // One controller publishes, only the daemon subscribes and keeps the newest.
            Service::Command | Service::EstimateEvent | Service::ControllerEvent => Qos {
                max_publishers: 1,
                max_subscribers: 1,
                buffer: limits.command_buffer,
                history: 0,
                safe_overflow: true,
            },
        }
    }
}

/// Nodes that may open one service: every client, every logger, the daemon's two (the
/// servo loop's and its observer waker's), and one spare for a node that died and is not
/// cleaned up yet.
fn max_nodes(limits: &IpcLimits) -> usize {
    limits.max_clients + limits.max_loggers + 3
}

/// Listeners of `which` event: every client on the estimate event; on the controller's
/// event the controller, and one spare for a controller that died and is not cleaned up yet.
fn max_listeners(limits: &IpcLimits, which: Service) -> usize {
    match which {
        Service::ControllerEvent => 2,
        _ => limits.max_clients,
    }
}

/// A node under `config`, with iceoryx2's signal handling off (the daemon handles SIGINT and
/// SIGTERM itself: the DAC goes to 0 V first).
pub(crate) fn create_node(config: &IpcConfig, name: &str) -> Result<Node<Ipc>, IpcSetupError> {
    let iox = config.iceoryx_config()?;
    let node_name = NodeName::new(name)
        .map_err(|e| IpcSetupError::Node(format!("node name `{name}`: {e:?}")))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(&iox)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| {
            // iceoryx2 reports a directory it may not write as an "InternalError": say what
            // it is.
            let root = PathBuf::from(iox.global.root_path().to_string());
            match denied_dir(&root) {
                Some(path) => permission_denied(path),
                None => IpcSetupError::Node(format!("{e:?}")),
            }
        })
}

/// The first of the root path and its node and service directories that this process may
/// not read, write and enter (or not even look at: a parent closed to it).
fn denied_dir(root: &std::path::Path) -> Option<PathBuf> {
    use std::os::unix::ffi::OsStrExt;
    [root.to_path_buf(), root.join("nodes"), root.join("services")].into_iter().find(|dir| {
        let Ok(c) = std::ffi::CString::new(dir.as_os_str().as_bytes()) else {
            return false;
        };
        // SAFETY: access(2) reads the NUL-terminated path, which lives for the call.
        let rc = unsafe { libc::access(c.as_ptr(), libc::R_OK | libc::W_OK | libc::X_OK) };
        // ENOENT: not made yet, iceoryx2 makes it; EACCES: no permission.
        rc != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::EACCES)
    })
}

fn permission_denied(path: PathBuf) -> IpcSetupError {
    // SAFETY: geteuid cannot fail.
    let uid = unsafe { libc::geteuid() };
    IpcSetupError::PermissionDenied { path, uid }
}

/// Opens or creates a publish-subscribe service with the daemon's settings. Opening (a
/// previous daemon's service still held by its clients) requires at least these settings.
pub(crate) fn daemon_pubsub<T: Debug + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    config: &IpcConfig,
    which: Service,
) -> Result<PubSub<T>, IpcSetupError> {
    let qos = Qos::of(which, &config.limits);
    pubsub_builder::<T>(node, config, which)?
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .subscriber_max_buffer_size(qos.buffer)
        .history_size(qos.history)
        .enable_safe_overflow(qos.safe_overflow)
        .subscriber_max_borrowed_samples(2)
        .max_nodes(max_nodes(&config.limits))
        .open_or_create()
        .map_err(|e| open_or_create_error(config.service_name(which), e))
}

/// Opens a publish-subscribe service the daemon created, with whatever settings it has.
pub(crate) fn client_pubsub<T: Debug + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    config: &IpcConfig,
    which: Service,
) -> Result<PubSub<T>, IpcSetupError> {
    pubsub_builder::<T>(node, config, which)?
        .open()
        .map_err(|e| open_error(config.service_name(which), e))
}

/// The builder of the publish-subscribe service `which` of `T` under `config`'s prefix.
fn pubsub_builder<T: Debug + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    config: &IpcConfig,
    which: Service,
) -> Result<publish_subscribe_builder::Builder<T, (), Ipc>, IpcSetupError> {
    let name = config.iox_service_name(which)?;
    Ok(node.service_builder(&name).publish_subscribe::<T>())
}

/// Opens or creates the event service `which` (daemon side: [`Service::EstimateEvent`] or
/// [`Service::ControllerEvent`]).
pub(crate) fn daemon_event(
    node: &Node<Ipc>,
    config: &IpcConfig,
    which: Service,
) -> Result<Event, IpcSetupError> {
    let name = config.iox_service_name(which)?;
    node.service_builder(&name)
        .event()
        .max_notifiers(1)
        .max_listeners(max_listeners(&config.limits, which))
        .event_id_max_value(EVENT_NEW_ESTIMATE)
        .max_nodes(max_nodes(&config.limits))
        .disable_notifier_created_event()
        .disable_notifier_dropped_event()
        .disable_notifier_dead_event()
        .open_or_create()
        .map_err(|e| match e {
            EventOpenOrCreateError::EventOpenError(
                EventOpenError::IncompatibleMessagingPattern,
            ) => IpcSetupError::Incompatible {
                service: config.service_name(which),
                reason: format!("{e:?}"),
            },
            e => IpcSetupError::Service {
                service: config.service_name(which),
                reason: format!("{e:?}"),
            },
        })
}

/// Opens the event service `which` the daemon created (clients, and the daemon's observer
/// waker).
pub(crate) fn client_event(
    node: &Node<Ipc>,
    config: &IpcConfig,
    which: Service,
) -> Result<Event, IpcSetupError> {
    let name = config.iox_service_name(which)?;
    node.service_builder(&name).event().open().map_err(|e| match e {
        EventOpenError::DoesNotExist => {
            IpcSetupError::NoDaemon { service: config.service_name(which) }
        }
        EventOpenError::InsufficientPermissions => {
            permission_denied(PathBuf::from(config.service_name(which)))
        }
        e => {
            IpcSetupError::Service { service: config.service_name(which), reason: format!("{e:?}") }
        }
    })
}

/// The event id of "a new estimate was published".
pub(crate) fn new_estimate_event() -> EventId {
    EventId::new(EVENT_NEW_ESTIMATE)
}

fn open_error(service: String, e: PublishSubscribeOpenError) -> IpcSetupError {
    use PublishSubscribeOpenError as E;
    match e {
        E::DoesNotExist => IpcSetupError::NoDaemon { service },
        E::InsufficientPermissions => permission_denied(PathBuf::from(service)),
        E::IncompatibleTypes
        | E::IncompatibleMessagingPattern
        | E::IncompatibleAttributes
        | E::IncompatibleOverflowBehavior => {
            IpcSetupError::Incompatible { service, reason: format!("{e:?}") }
        }
        e => IpcSetupError::Service { service, reason: format!("{e:?}") },
    }
}

fn open_or_create_error(service: String, e: PublishSubscribeOpenOrCreateError) -> IpcSetupError {
    match e {
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(open) => {
            match open_error(service, open) {
                // The service exists, so "does not exist" cannot mean "no daemon" here.
                IpcSetupError::NoDaemon { service } => {
                    IpcSetupError::Service { service, reason: format!("{open:?}") }
                }
                other => other,
            }
        }
        e => IpcSetupError::Service { service, reason: format!("{e:?}") },
    }
}

/// A port that could not be created, with the service it was for.
pub(crate) fn port_error(
    port: &'static str,
    config: &IpcConfig,
    which: Service,
    e: impl Debug,
) -> IpcSetupError {
    IpcSetupError::Port { port, service: config.service_name(which), reason: format!("{e:?}") }
}

/// The one publisher a service allows, loaning one sample at a time and never blocking:
/// without safe overflow (raw) a full subscriber loses the new sample. When the slot is
/// taken, `taken` names the error (another daemon, another controller).
pub(crate) fn single_publisher<T: Debug + ZeroCopySend + 'static>(
    service: &PubSub<T>,
    config: &IpcConfig,
    which: Service,
    taken: fn(String) -> IpcSetupError,
) -> Result<Publisher<Ipc, T, ()>, IpcSetupError> {
    service
        .publisher_builder()
        .max_loaned_samples(1)
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| match e {
            PublisherCreateError::ExceedsMaxSupportedPublishers => {
                taken(config.service_name(which))
            }
            e => port_error("publisher", config, which, e),
        })
}
