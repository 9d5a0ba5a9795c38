// speed_controller.cpp: a velocity PI controller in C++ over libstampd_client (stampd.h).
//
// Usage: speed_controller PREFIX ROOT SPEED CYCLES
//   PREFIX  the daemon's service prefix ("-" for the default)
//   ROOT    the daemon's iceoryx2 root ("-" for iceoryx2's default)
//   SPEED   the set speed, counts/s
//   CYCLES  how many estimates to answer
//
// It holds the motor at SPEED on stampd's velocity estimate (the fit's derivative, which a
// count difference at 1 kHz cannot give: one count per cycle is 1000 counts/s), and prints
// the mean and RMS speed error of the last half of the run. Build: see CMakeLists.txt.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "stampd.h"

namespace {

// An open connection to one daemon; closed (after a zero command) when it goes out of scope.
class Client {
public:
    Client(const char *prefix, const char *root, bool controller) : controller_(controller) {
        check(stampd_open(prefix, root, controller ? 1 : 0, &client_), "stampd_open");
    }
    ~Client() {
        if (controller_) {
            stampd_send_command(client_, last_cycle_, 0.0, STAMPD_COMMAND_ZERO);
        }
        stampd_close(client_);
    }
    Client(const Client &) = delete;
    Client &operator=(const Client &) = delete;

    // The next estimate; false on a timeout.
    bool wait(uint64_t timeout_ns, stampd_estimate_sample_t &out) {
        stampd_status_t st = stampd_wait(client_, timeout_ns, STAMPD_WAIT_EVENT, &out);
        if (st == STAMPD_TIMEOUT) {
            return false;
        }
        check(st, "stampd_wait");
        return true;
    }

    void command(uint64_t cycle, double volts) {
        check(stampd_send_command(client_, cycle, volts, STAMPD_COMMAND_ENABLE),
              "stampd_send_command");
        last_cycle_ = cycle;
    }

    stampd_stats_t stats() {
        stampd_stats_t s;
        check(stampd_stats(client_, &s), "stampd_stats");
        return s;
    }

private:
    static void check(stampd_status_t st, const char *what) {
        if (st != STAMPD_OK) {
            throw std::runtime_error(std::string(what) + ": " + stampd_status_str(st));
        }
    }

    stampd_client_t *client_ = nullptr;
    bool controller_;
    uint64_t last_cycle_ = 0;
};

// PI on the velocity error with anti-windup: the integral stops where the output saturates.
class SpeedPi {
public:
    double update(double error, double dt) {
        double candidate = std::clamp(integral_ + ki * error * dt, -limit, limit);
        double u = kp * error + candidate;
        double out = std::clamp(u, -limit, limit);
        if (out == u || (error > 0) != (u > 0)) {
            integral_ = candidate;
        }
        return out;
    }

    static constexpr double kp = 2e-4;  // V per count/s
    static constexpr double ki = 4e-3;  // V per count
    static constexpr double limit = 5.0;

private:
    double integral_ = 0.0;
};

constexpr double kClockHz = 20e6;  // the MicroGiant's 20 MHz time-stamp clock

const char *dash_is_null(const char *arg) { return std::strcmp(arg, "-") == 0 ? nullptr : arg; }

}  // namespace

int main(int argc, char **argv) {
    if (argc != 5) {
        std::fprintf(stderr, "usage: %s PREFIX ROOT SPEED CYCLES\n", argv[0]);
        return 2;
    }
    const double speed = std::atof(argv[3]);
    const long cycles = std::atol(argv[4]);
    if (cycles <= 0) {
        std::fprintf(stderr, "CYCLES: %s is not a positive number\n", argv[4]);
        return 2;
    }
    try {
        Client client(dash_is_null(argv[1]), dash_is_null(argv[2]), true);
        SpeedPi pi;
        stampd_estimate_sample_t s{};
        uint64_t prev_ticks = 0;
        double sum = 0.0, sum_sq = 0.0;
        long tail = 0, timeouts = 0;
        for (long k = 0; k < cycles; k++) {
            if (!client.wait(1000000000ull, s)) {
                if (++timeouts >= 10) {
                    throw std::runtime_error("stampd_wait: no estimate in 10 s");
                }
                k--;  // a slow daemon: wait again
                continue;
            }
            double dt = k == 0 ? 0.0 : double(s.freeze_ticks - prev_ticks) / kClockHz;
            prev_ticks = s.freeze_ticks;
            double error = speed - s.velocity;
            client.command(s.cycle, pi.update(error, dt));
            if (k >= cycles / 2) {
                sum += error;
                sum_sq += error * error;
                tail++;
            }
        }
        stampd_stats_t stats = client.stats();
        std::printf("daemon: %.1f Hz, %llu cycles\n", stats.rate_hz,
                    static_cast<unsigned long long>(stats.cycles));
        std::printf("mean_speed_error=%.3f rms_speed_error=%.3f cycles=%ld\n", sum / tail,
                    std::sqrt(sum_sq / tail), cycles);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "speed_controller: %s\n", e.what());
        return 1;
    }
    return 0;
}
