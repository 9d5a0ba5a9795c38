//! The names of the daemon's iceoryx2 services.

/// The service-name prefix of the simulated device's daemon, the default everywhere.
pub const DEFAULT_PREFIX: &str = "stampd/sim0";

/// The event id the daemon's notifier sends on [`Service::EstimateEvent`] after each
/// published estimate.
pub const EVENT_NEW_ESTIMATE: usize = 1;

/// One of the daemon's services. Every one lives under a prefix, normally
/// `stampd/<device>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Service {
    /// Publish-subscribe of [`EstimateSample`](crate::EstimateSample), for every client but
    /// the controller and the loggers: the daemon's relay thread republishes each estimate of
    /// [`Service::ControllerEstimate`] here, unchanged (its `sequence` kept), so the servo
    /// loop's cost does not grow with these subscribers.
    Estimate,
    /// Publish-subscribe of [`RawSnapshot`](crate::RawSnapshot); the daemon publishes.
    Raw,
    /// Publish-subscribe of [`Stats`](crate::Stats); the daemon publishes.
    Stats,
    /// Publish-subscribe of [`Command`](crate::Command); one controller publishes, the
    /// daemon subscribes.
    Command,
    /// Event: [`EVENT_NEW_ESTIMATE`] after each estimate, for clients that block (every
    /// client but the controller). The daemon signals it from a thread of its own, after
    /// the controller's.
    EstimateEvent,
    /// Event: [`EVENT_NEW_ESTIMATE`] after each estimate, for the controller alone (the
    /// client that holds [`Service::Command`]). The servo loop signals it itself, so its
    /// cost per cycle does not depend on how many other clients wait.
    ControllerEvent,
    /// Publish-subscribe of [`Units`](crate::Units), once at start with history 1; the
    /// daemon publishes.
    Units,
    /// Publish-subscribe of [`EstimateSample`](crate::EstimateSample), the servo loop's own:
    /// the controller (the client that holds [`Service::Command`]), the loggers (the clients
    /// of [`Service::Raw`], which pair each snapshot with its estimate) and the daemon's relay
    /// subscribe, whatever the number of other clients.
    ControllerEstimate,
}

impl Service {
    /// Every service, in a fixed order.
    pub const ALL: [Service; 8] = [
        Service::Estimate,
        Service::Raw,
        Service::Stats,
        Service::Command,
        Service::EstimateEvent,
        Service::ControllerEvent,
        Service::Units,
        Service::ControllerEstimate,
    ];

    /// The last path element of the service's name: `estimate`, `raw`, `stats`, `command`,
    /// `estimate-event`, `ctl-event`, `units`, `ctl-estimate`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Service::Estimate => "estimate",
            Service::Raw => "raw",
            Service::Stats => "stats",
            Service::Command => "command",
            Service::EstimateEvent => "estimate-event",
            Service::ControllerEvent => "ctl-event",
            Service::Units => "units",
            Service::ControllerEstimate => "ctl-estimate",
        }
    }
}

/// The full iceoryx2 service name: `<prefix>/<suffix>` (a trailing `/` of the prefix is not
/// doubled). Allocates: call it at start-up, never per cycle.
pub fn service_name(prefix: &str, which: Service) -> String {
    let prefix = prefix.strip_suffix('/').unwrap_or(prefix);
    let mut name = String::with_capacity(prefix.len() + 1 + which.suffix().len());
    name.push_str(prefix);
    name.push('/');
    name.push_str(which.suffix());
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_prefix_slash_suffix() {
        assert_eq!(service_name(DEFAULT_PREFIX, Service::Estimate), "stampd/sim0/estimate");
        assert_eq!(service_name("stampd/mg1/", Service::Raw), "stampd/mg1/raw");
        assert_eq!(service_name("p", Service::Stats), "p/stats");
        assert_eq!(service_name("p", Service::Command), "p/command");
        assert_eq!(service_name("p", Service::EstimateEvent), "p/estimate-event");
        assert_eq!(service_name("p", Service::ControllerEvent), "p/ctl-event");
        assert_eq!(service_name("p", Service::ControllerEstimate), "p/ctl-estimate");
    }

    #[test]
    fn names_are_distinct() {
        for a in Service::ALL {
            for b in Service::ALL {
                assert_eq!(a == b, service_name("x", a) == service_name("x", b));
            }
        }
    }
}
