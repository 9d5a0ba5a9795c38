"""stampd's shared-memory types and services for Python, on iceoryx2's official package.

The classes mirror ``shm-schema`` (and ``stampd.h``) field for field; the iceoryx2 type name
of each (``type_name()``) carries its layout version, so a daemon with another layout is
refused when a service is opened instead of being misread. ``tests/python.rs``
checks every size, alignment and field offset against the Rust types.

    import stampd
    node = stampd.node(root="/tmp/my-root")          # root: the daemon's [ipc] root
    estimates = stampd.open_estimates(node, "stampd/sim0")

Needs ``iceoryx2`` at the version of the daemon's (requirements.txt). iceoryx2 resources are
owner-only: run as the daemon's user.
"""

import argparse
import ctypes
import sys
from ctypes import c_double, c_int64, c_uint8, c_uint16, c_uint32, c_uint64

import iceoryx2 as iox2

DEFAULT_PREFIX = "stampd/sim0"
EVENT_NEW_ESTIMATE = 1
NO_CYCLE = 2**64 - 1
STAMP_REGISTERS = 5
RAW_CHANNELS = 2
ADC_INPUTS = 4
LATENCY_BUCKETS = 64

# Stats.record_state: the daemon's own recording ([record]).
RECORD_OFF = 0
RECORD_ACTIVE = 1
RECORD_STOPPED = 2

COMMAND_ENABLE = 1 << 0
COMMAND_ZERO = 1 << 1

# EstimateSample.flags: bits 0..15 the estimator's, 16..31 the daemon's (stampd.h).
FLAGS = {
    "no_stamps": 1 << 0,
    "clamped": 1 << 1,
    "velocity_bounded": 1 << 2,
    "reduced_order": 1 << 3,
    "lost_transitions": 1 << 4,
    "direction_guessed": 1 << 5,
    "no_velocity": 1 << 6,
    "correction_clamped": 1 << 12,
    "deadline_missed": 1 << 16,
    "rt_not_obtained": 1 << 17,
    "watchdog_tripped": 1 << 18,
    "device_error": 1 << 19,
    "glitch": 1 << 20,
    "output_clamped": 1 << 21,
    "lost_stamps": 1 << 22,
    "no_controller": 1 << 23,
    "device_reconnected": 1 << 24,
    "predicted": 1 << 25,
    "stopping": 1 << 26,
    "time_stuck": 1 << 27,
    "not_finite": 1 << 28,
}


def flag_names(bits):
    """The names of the flags set in ``bits``, e.g. ``["clamped", "predicted"]``."""
    return [name for name, bit in FLAGS.items() if bits & bit]


class SampleQuality(ctypes.Structure):
    """How far an estimate can be trusted."""

    _fields_ = [
        ("residual", c_double),
        ("age_ticks", c_uint64),
        ("stamps_used", c_uint8),
        ("order", c_uint8),
        ("_reserved", c_uint8 * 6),
    ]

    @staticmethod
    def type_name():
        return "stampd::SampleQuality::v1"


class EstimateSample(ctypes.Structure):
    """One servo cycle's estimate (``<prefix>/ctl-estimate``, ``<prefix>/estimate``): counts, counts/s, device ticks."""

    _fields_ = [
        ("sequence", c_uint64),
        ("cycle", c_uint64),
        ("freeze_ticks", c_uint64),
        ("freeze_ns", c_uint64),
        ("publish_ns", c_uint64),
        ("position", c_double),
        ("velocity", c_double),
        ("acceleration", c_double),
        ("count", c_int64),
        ("reference_count", c_int64),
        ("quality", SampleQuality),
        ("flags", c_uint32),
        ("reference_valid", c_uint8),
        ("_reserved", c_uint8 * 3),
        ("wake_latency_ns", c_int64),
        ("command_volts", c_double),
        ("command_cycle", c_uint64),
        ("analog_position", c_double),
        ("analog_rough", c_double),
        ("analog_flags", c_uint32),
        ("analog_enabled", c_uint8),
        ("_reserved_analog", c_uint8 * 3),
        ("command_ns", c_uint64),
        ("command_deadline_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "stampd::EstimateSample::v3"


class RawStampPair(ctypes.Structure):
    """One (count, stamp) register pair as read."""

    _fields_ = [("count", c_uint32), ("_reserved", c_uint32), ("stamp", c_uint64)]

    @staticmethod
    def type_name():
        return "stampd::RawStampPair::v1"


class RawChannel(ctypes.Structure):
    """One channel's frozen registers."""

    _fields_ = [
        ("count", c_int64),
        ("counter_raw", c_uint32),
        ("status", c_uint16),
        ("skip_delay", c_uint16),
        ("pairs", RawStampPair * STAMP_REGISTERS),
        ("trigger_mode", c_uint8),
        ("new_transitions", c_uint8),
        ("lost", c_uint8),
        ("enabled", c_uint8),
        ("_reserved", c_uint8 * 4),
    ]

    @staticmethod
    def type_name():
        return "stampd::RawChannel::v1"


class RawSnapshot(ctypes.Structure):
    """Everything read at one freeze (``<prefix>/raw``)."""

    _fields_ = [
        ("sequence", c_uint64),
        ("cycle", c_uint64),
        ("freeze_ticks", c_uint64),
        ("system_time_raw", c_uint64),
        ("freeze_ns", c_uint64),
        ("channels", RawChannel * RAW_CHANNELS),
        ("dac_volts", c_double),
        ("adc_raw", c_uint16 * ADC_INPUTS),
        ("flags", c_uint32),
        ("_reserved", c_uint32),
    ]

    @staticmethod
    def type_name():
        return "stampd::RawSnapshot::v1"


class Stats(ctypes.Structure):
    """Statistics since start (``<prefix>/stats``); latencies in ns."""

    _fields_ = [
        ("sequence", c_uint64),
        ("cycles", c_uint64),
        ("overruns", c_uint64),
        ("device_errors", c_uint64),
        ("reconnects", c_uint64),
        ("watchdog_trips", c_uint64),
        ("glitches", c_uint64),
        ("lost_stamp_cycles", c_uint64),
        ("wake_latency_min_ns", c_int64),
        ("wake_latency_max_ns", c_int64),
        ("wake_latency_mean_ns", c_double),
        ("compute_max_ns", c_uint64),
        ("compute_mean_ns", c_double),
        ("rate_hz", c_double),
        ("uptime_ns", c_uint64),
        ("controllers", c_uint32),
        ("estimate_subscribers", c_uint32),
        ("raw_subscribers", c_uint32),
        ("rt_obtained", c_uint8),
        ("_reserved", c_uint8 * 3),
        ("wake_latency_histogram", c_uint64 * LATENCY_BUCKETS),
        ("commands_late", c_uint64),
        ("commands_same_cycle", c_uint64),
        ("watchdog_cycles", c_uint64),
        ("command_deadline_ns", c_uint64),
        ("time_stuck_cycles", c_uint64),
        ("time_stuck_episodes", c_uint64),
        ("nonfinite_cycles", c_uint64),
        ("record_state", c_uint32),
        ("relay_lost", c_uint32),  # estimates the relay's clients missed (was _reserved_record)
        ("record_cycles", c_uint64),
        ("record_lost_cycles", c_uint64),
        ("record_lost_transition_cycles", c_uint64),
        ("record_refused_rows", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "stampd::Stats::v3"


class Command(ctypes.Structure):
    """A controller's command (``<prefix>/command``)."""

    _fields_ = [
        ("sequence", c_uint64),
        ("cycle_answered", c_uint64),
        ("volts", c_double),
        ("flags", c_uint32),
        ("_reserved", c_uint32),
    ]

    @staticmethod
    def type_name():
        return "stampd::Command::v1"


UNITS_NAME_LEN = 24


class Units(ctypes.Structure):
    """The daemon's [units] (``<prefix>/units``, history 1): ``offset + counts * per_count``."""

    _fields_ = [("per_count", c_double), ("offset", c_double), ("name", ctypes.c_char * UNITS_NAME_LEN)]

    @staticmethod
    def type_name():
        return "stampd::Units::v1"

    def position(self, counts):
        """A position in counts, in these units."""
        return self.offset + counts * self.per_count

    def counts(self, value):
        """A position in these units, in counts."""
        return (value - self.offset) / self.per_count

    def rate(self, counts_per_s):
        """A velocity in counts/s, in units/s."""
        return counts_per_s * self.per_count

    def unit_name(self):
        return self.name.decode("utf-8", "replace")


# Every shared type, for the layout test.
TYPES = [SampleQuality, EstimateSample, RawStampPair, RawChannel, RawSnapshot, Stats, Command, Units]


def node(root=None, name="stampd-python"):
    """An iceoryx2 node under the daemon's iceoryx2 ``root`` (None: iceoryx2's default)."""
    config = iox2.config.default()
    if root is not None:
        root = str(root)
        config.global_cfg.root_path = iox2.Path.new(root if root.endswith("/") else root + "/")
    return iox2.NodeBuilder.new().name(iox2.NodeName.new(name)).config(config).create(
        iox2.ServiceType.Ipc
    )


def _service(node, prefix, suffix, payload):
    name = iox2.ServiceName.new(prefix.rstrip("/") + "/" + suffix)
    return node.service_builder(name).publish_subscribe(payload).open()


def open_estimates(node, prefix=DEFAULT_PREFIX):
    """A subscriber of the daemon's estimates, for every client but the controller (and a
    logger of raw snapshots, which uses ``open_controller_estimates``): the
    daemon's relay thread republishes each one of the servo loop's here, unchanged (raises
    iox2.PublishSubscribeOpenError when no daemon serves ``prefix``). A controller uses
    ``open_controller_estimates``."""
    return _service(node, prefix, "estimate", EstimateSample).subscriber_builder().create()


def open_controller_estimates(node, prefix=DEFAULT_PREFIX):
    """The controller's subscriber of the servo loop's own estimates (``<prefix>/ctl-estimate``:
    only the controller, the loggers of raw snapshots and the daemon's relay subscribe, one
    thread hop before ``open_estimates``)."""
    return _service(node, prefix, "ctl-estimate", EstimateSample).subscriber_builder().create()


def open_stats(node, prefix=DEFAULT_PREFIX):
    """A subscriber of the daemon's statistics."""
    return _service(node, prefix, "stats", Stats).subscriber_builder().create()


def open_units(node, prefix=DEFAULT_PREFIX):
    """A subscriber of the daemon's units: they arrive with the first estimate."""
    return _service(node, prefix, "units", Units).subscriber_builder().create()


def open_estimate_event(node, prefix=DEFAULT_PREFIX):
    """A listener woken after each published estimate (signalled by the daemon's relay
    thread once it has republished it, after the controller's). A controller uses ``open_controller_event``."""
    name = iox2.ServiceName.new(prefix.rstrip("/") + "/estimate-event")
    return node.service_builder(name).event().open().listener_builder().create()


def open_controller_event(node, prefix=DEFAULT_PREFIX):
    """The controller's listener, woken after each published estimate by the servo loop
    itself (one thread hop before ``open_estimate_event``'s listeners)."""
    name = iox2.ServiceName.new(prefix.rstrip("/") + "/ctl-event")
    return node.service_builder(name).event().open().listener_builder().create()


def daemon_present(node, prefix=DEFAULT_PREFIX):
    """Whether a daemon still publishes estimates under ``prefix`` (the ports of one that
    was killed are cleaned up first, so it counts as gone)."""
    try:
        service = _service(node, prefix, "estimate", EstimateSample)
    except iox2.PublishSubscribeOpenError:
        return False
    service.try_cleanup_dead_nodes()
    return service.dynamic_config.number_of_publishers > 0


def open_commands(node, prefix=DEFAULT_PREFIX):
    """The command publisher: only one controller at a time gets it. A controller opens it
    before the estimates, so the daemon sees it attached for every estimate it receives."""
    return _service(node, prefix, "command", Command).publisher_builder().create()


def client_arguments(doc):
    """An argument parser described by the first line of ``doc``, with the options every
    client shares: ``--prefix`` and ``--ipc-root`` (as ``stampctl``'s)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--prefix", default=DEFAULT_PREFIX, help="the daemon's service prefix")
    parser.add_argument("--ipc-root", "--root", dest="root", help="the daemon's iceoryx2 root ([ipc] root)")
    return parser


def open_or_exit(program, node, prefix, *openers):
    """``opener(node, prefix)`` of each opener (``open_estimates``, ...), in order, or the end
    of ``program`` saying why not: no daemon serves ``prefix``, or the one that does has
    other types than these."""
    try:
        return [opener(node, prefix) for opener in openers]
    except iox2.PublishSubscribeOpenError as e:
        if "DoesNotExist" in str(e):
            sys.exit(f"{program}: no stampd serves {prefix}")
        sys.exit(f"{program}: the daemon under {prefix} has other types than stampd.py ({e})")


def wait_or_exit(event, node, prefix, program, progress):
    """Blocks until the daemon under ``prefix`` signals ``event`` (a listener of
    ``open_estimate_event`` or ``open_controller_event``); ends ``program`` with ``progress`` (what it did so far) when the
    daemon is gone. Only the daemon's end stops the wait, not a silence: on a loaded machine
    (or a daemon waiting out a slow start) an estimate may be late by seconds."""
    timeout = iox2.Duration.from_secs(1)
    while not event.timed_wait(timeout):
        if not daemon_present(node, prefix):
            sys.exit(f"{program}: the daemon is gone after {progress}")


def receive_all(subscriber):
    """Every sample received since the last call, oldest first, as copies."""
    out = []
    while True:
        sample = subscriber.receive()
        if sample is None:
            return out
        payload = sample.payload().contents
        copy = type(payload)()
        ctypes.pointer(copy)[0] = payload
        out.append(copy)
