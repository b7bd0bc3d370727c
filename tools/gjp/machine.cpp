#include "machine.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <thread>
#include <vector>

namespace gjp::cli {

std::string cpu_model_name() {
    // A VM's model name can be as bare as "AMD EPYC": the family and model
    // numbers tell the core generation apart (26/2: Zen 5), and the widest
    // vector ISA the schedules care about.
    std::ifstream f("/proc/cpuinfo");
    std::string line, name = "unknown CPU", family, model, isa = "SSE";
    auto value = [&] {
        const size_t colon = line.find(':');
        return colon == std::string::npos || colon + 2 > line.size() ? std::string() : line.substr(colon + 2);
    };
    while (std::getline(f, line) && line.find_first_not_of(" \t") != std::string::npos) {
        if (line.rfind("model name", 0) == 0) name = value();
        else if (line.rfind("cpu family", 0) == 0) family = value();
        else if (line.rfind("model\t", 0) == 0) model = value();
        else if (line.rfind("flags", 0) == 0) {
            const std::string flags = value() + " ";
            if (flags.find(" avx512f ") != std::string::npos) isa = "AVX-512";
            else if (flags.find(" avx2 ") != std::string::npos) isa = "AVX2";
        }
    }
    if (family.empty()) return name;
    return name + " (family " + family + " model " + model + ", " + isa + ")";
}

std::string machine_description() {
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    return std::string(date) + ", " + cpu_model_name() + ", " + std::to_string(std::thread::hardware_concurrency()) +
           " threads (shared machine)";
}

double memory_triad_gb_per_s() {
    constexpr size_t n = size_t(16) << 20;  // floats per array: 64 MiB
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<float> a(n), b(n), c(n);
    auto in_slices = [&](auto &&body) {
        std::vector<std::thread> pool;
        for (unsigned t = 0; t < threads; t++)
            pool.emplace_back([&, t] { body(n * t / threads, n * (t + 1) / threads); });
        for (std::thread &th : pool) th.join();
    };
    // Each thread touches its own slice first (its pages near it), then the passes.
    in_slices([&](size_t lo, size_t hi) {
        for (size_t i = lo; i < hi; i++) a[i] = 0.0f, b[i] = 1.0f, c[i] = 2.0f;
    });
    std::vector<double> seconds;
    for (int pass = 0; pass < 5; pass++) {
        const auto t0 = std::chrono::steady_clock::now();
        in_slices([&](size_t lo, size_t hi) {
            float *__restrict pa = a.data();
            const float *__restrict pb = b.data(), *__restrict pc = c.data();
            for (size_t i = lo; i < hi; i++) pa[i] = pb[i] + 0.5f * pc[i];
        });
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(seconds.begin(), seconds.end());
    if (a[n / 2] != 2.0f) return 0.0;  // (keeps the passes; 1 + 0.5 x 2)
    return 12.0 * double(n) / seconds[seconds.size() / 2] * 1e-9;
}

std::string autoscheduler_machine_params() {
    long cache = 0;
    for (int index = 3; index >= 0 && cache == 0; index--) {
        std::ifstream f("/sys/devices/system/cpu/cpu0/cache/index" + std::to_string(index) + "/size");
        std::string s;
        if (f >> s) cache = std::atol(s.c_str()) * (s.back() == 'M' ? 1 << 20 : s.back() == 'K' ? 1 << 10 : 1);
    }
    if (cache == 0) cache = 8 << 20;
    return std::to_string(std::max(1u, std::thread::hardware_concurrency())) + "," + std::to_string(cache) + ",40";
}

}  // namespace gjp::cli
