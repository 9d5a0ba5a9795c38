"""A position PID controller in Python over stampd's services.

    python3 controller.py [--prefix stampd/sim0] [--ipc-root DIR] [--step 100] [--cycles 1500]

Answers each estimate with a command tagged with its cycle, steps the set point by STEP
counts from where the motor is, and prints the mean and largest error of the last quarter:
``mean_error=E max_error=M``. The gains suit the simulated motor (hw-sim).
"""

import sys

import iceoryx2 as iox2

import stampd

KP, KI, KD = 0.01, 0.07, 0.0004  # V per count, V per count·s, V per count/s
LIMIT = 5.0  # V
CLOCK_HZ = 20e6  # the MicroGiant's time-stamp clock


def clamp(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


class Pid:
    """PID with anti-windup: the integral stops while the output saturates."""

    def __init__(self):
        self.integral = 0.0

    def update(self, error, velocity, dt):
        candidate = clamp(self.integral + KI * error * dt, -LIMIT, LIMIT)
        u = KP * error + candidate - KD * velocity
        out = clamp(u, -LIMIT, LIMIT)
        if out == u or (error > 0) != (u > 0):
            self.integral = candidate
        return out


def send(publisher, sequence, cycle, volts, flags):
    publisher.send_copy(stampd.Command(sequence=sequence, cycle_answered=cycle, volts=volts, flags=flags))


def main():
    parser = stampd.client_arguments(__doc__)
    parser.add_argument("--step", type=float, default=100.0, help="step, counts")
    parser.add_argument("--cycles", type=int, default=1500, help="estimates to answer")
    args = parser.parse_args()

    node = stampd.node(args.root)
    try:
        # The command publisher first: every estimate received was published while the
        # daemon saw this controller attached, so it waits for (or applies) each answer.
        commands, estimates, event = stampd.open_or_exit(
            "controller", node, args.prefix, stampd.open_commands, stampd.open_controller_estimates, stampd.open_controller_event
        )
    except iox2.PublisherCreateError as e:
        sys.exit(f"controller: another controller holds {args.prefix}/command ({e})")

    pid, target, prev_ticks = Pid(), None, None
    tail_errors, cycle, answered = [], 0, 0
    while answered < args.cycles:
        stampd.wait_or_exit(event, node, args.prefix, "controller", f"{answered} answers")
        samples = stampd.receive_all(estimates)
        if not samples:
            continue
        s = samples[-1]  # a controller answers the newest estimate only
        if target is None:
            target, prev_ticks = s.position + args.step, s.freeze_ticks
        dt = (s.freeze_ticks - prev_ticks) / CLOCK_HZ
        prev_ticks, cycle = s.freeze_ticks, s.cycle
        error = target - s.position
        send(commands, answered, cycle, pid.update(error, s.velocity, dt), stampd.COMMAND_ENABLE)
        answered += 1
        if answered > args.cycles - args.cycles // 4:
            tail_errors.append(error)
    send(commands, answered, cycle, 0.0, stampd.COMMAND_ZERO)
    mean = sum(tail_errors) / len(tail_errors)
    print(f"mean_error={mean:.6f} max_error={max(abs(e) for e in tail_errors):.6f} cycles={answered}")


if __name__ == "__main__":
    main()
