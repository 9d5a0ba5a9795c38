"""Print stampd's estimates as they come, and count the ones this client missed.

    python3 subscriber.py [--prefix stampd/sim0] [--ipc-root DIR] [--cycles N]

Blocks on the daemon's estimate event (no polling), reads every estimate in order and
checks ``sequence`` has no gaps. The last line is a summary: ``received=N gaps=G``.
"""

import stampd


def main():
    parser = stampd.client_arguments(__doc__)
    parser.add_argument("--cycles", "--count", dest="count", type=int, default=1000, help="estimates to receive")
    parser.add_argument("--every", type=int, default=100, help="print every N-th estimate")
    args = parser.parse_args()

    node = stampd.node(args.root)
    estimates, units_subscriber, event = stampd.open_or_exit(
        "subscriber", node, args.prefix, stampd.open_estimates, stampd.open_units, stampd.open_estimate_event
    )

    received, gaps, last, units = 0, 0, None, stampd.Units(1.0, 0.0, b"counts")
    while received < args.count:
        stampd.wait_or_exit(event, node, args.prefix, "subscriber", f"{received} estimates")
        for u in stampd.receive_all(units_subscriber):
            units = u  # the daemon's [units]: they come with the first estimate
        for s in stampd.receive_all(estimates):
            if received == args.count:
                break  # more came in one wake-up than were asked for: N means N
            if last is not None and s.sequence != last + 1:
                gaps += s.sequence - last - 1
            last = s.sequence
            received += 1
            if received % args.every == 0:
                flags = ",".join(stampd.flag_names(s.flags)) or "-"
                name = units.unit_name()
                print(
                    f"cycle {s.cycle:7d}  position {units.position(s.position):10.3f} {name}  "
                    f"velocity {units.rate(s.velocity):9.1f} {name}/s  "
                    f"wake-up {s.wake_latency_ns / 1000:7.1f} µs  flags {flags}"
                )
    print(f"received={received} gaps={gaps}")


if __name__ == "__main__":
    main()
