#include "machine.h"

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <thread>

namespace gjp::cli {

std::string cpu_model_name() {
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown CPU";
}

std::string machine_description() {
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    return std::string(date) + ", " + cpu_model_name() + ", " + std::to_string(std::thread::hardware_concurrency()) +
           " threads (shared machine)";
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
