#include "tune_results.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.h"
#include "gjp/error.h"

namespace gjp::tune {

namespace fs = std::filesystem;

namespace {

// By the interleaved ratio where both have one (the default of the class
// ran), else by time.
bool faster(const Result &a, const Result &b) {
    return a.vs_default > 0 && b.vs_default > 0 ? a.vs_default < b.vs_default : a.median_ms < b.median_ms;
}

}  // namespace

// The last line of a compiler or run error that says what went wrong.
std::string short_reason(const std::string &what) {
    std::string best, line;
    std::istringstream in(what);
    while (std::getline(in, line))
        if (line.find("rror") != std::string::npos || line.find("Condition failed") != std::string::npos) best = line;
    if (best.empty()) best = what.substr(0, what.find('\n'));
    if (best.size() > 160) best = best.substr(0, 157) + "...";
    return best;
}

static std::string params_text(const std::map<std::string, std::string> &p) {
    std::string out;
    for (const auto &[k, v] : p) out += (out.empty() ? "" : " ") + k + "=" + v;
    return out;
}

void print_row(const Result &r, int index) {
    char agreement[32] = "-", timing[64] = "-", ratio[32] = "-";
    if (r.rel_l2 >= 0) std::snprintf(agreement, sizeof agreement, "%.1e", r.rel_l2);
    if (r.status == "ok") std::snprintf(timing, sizeof timing, "%.3f / %.3f", r.median_ms, r.min_ms);
    if (r.vs_default > 0) std::snprintf(ratio, sizeof ratio, "%.2f", r.vs_default);
    std::printf(
        "| %2d | %-40s | %-20s | %6.1f | %7s | %-17s | %5s | %s |\n", index, r.candidate.label.c_str(),
        r.scene_class.c_str(), r.compile_s, agreement, timing, ratio,
        r.status == "ok" ? (r.candidate.is_default ? "ok (default)" : "ok") : ("rejected: " + r.reason).c_str());
    std::fflush(stdout);
}

void print_header() {
    std::printf(
        "| # | candidate | scene class | compile s | rel l2 | ms/projection median / min | x default "
        "(interleaved) | status |\n|---|---|---|---|---|---|---|---|\n");
}

nlohmann::json to_json(const Result &r) {
    return {{"label", r.candidate.label},
            {"scene_class", r.scene_class},
            {"form", to_string(r.candidate.form)},
            {"params", r.candidate.params},
            {"autoscheduler", r.candidate.autoscheduler},
            {"default", r.candidate.is_default},
            {"function_name", r.function_name},
            {"library_dir", r.library_dir},
            {"compile_s", r.compile_s},
            {"rel_l2", r.rel_l2},
            {"status", r.status},
            {"reason", r.reason},
            {"ms_per_projection_median", r.median_ms},
            {"ms_per_projection_min", r.min_ms},
            {"default_ms_per_projection_interleaved", r.default_median_ms},
            {"time_over_default", r.vs_default}};
}

static std::string csv_field(const std::string &s) {
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

// Replaces the entries of the same (scene class, target, model) in the tuning
// file by the chosen ones, keeping every other entry.
void update_tuned_file(const std::string &path, const std::vector<nlohmann::json> &chosen) {
    nlohmann::json file = {{"schedules", nlohmann::json::array()}};
    if (fs::exists(path)) {
        std::ifstream f(path);
        try {
            f >> file;
        } catch (const nlohmann::json::exception &e) {
            throw Error(path + " is not valid JSON (" + e.what() + "); not overwritten");
        }
        if (!file.contains("schedules") || !file["schedules"].is_array())
            throw Error(path + " has no \"schedules\" list; not overwritten");
    }
    nlohmann::json kept = nlohmann::json::array();
    for (const nlohmann::json &e : file["schedules"]) {
        bool replaced = false;
        for (const nlohmann::json &c : chosen)
            replaced = replaced || (e.value("scene_class", "") == c["scene_class"] &&
                                    e.value("target", "") == c["target"] && e.value("model", "") == c["model"]);
        if (!replaced) kept.push_back(e);
    }
    for (const nlohmann::json &c : chosen) kept.push_back(c);
    file["schedules"] = kept;
    write_text_file(path, file.dump(2) + "\n");
}

std::map<std::string, const Result *> choose_per_scene_class(const std::vector<Result> &results, double min_gain,
                                                             std::map<std::string, const Result *> &defaults) {
    std::map<std::string, const Result *> best;
    for (const Result &r : results) {
        if (r.status != "ok") continue;
        if (!best.count(r.scene_class) || faster(r, *best[r.scene_class])) best[r.scene_class] = &r;
        if (r.candidate.is_default) defaults[r.scene_class] = &r;
    }
    // On a shared machine a few per cent is noise.
    for (auto &[scene_class, r] : best)
        if (defaults.count(scene_class) && r->vs_default > 1.0 - min_gain) r = defaults[scene_class];
    return best;
}

void print_agreeing(const std::vector<Result> &results) {
    print_header();
    std::vector<const Result *> sorted;
    for (const Result &r : results)
        if (r.status == "ok") sorted.push_back(&r);
    std::sort(sorted.begin(), sorted.end(), [](const Result *a, const Result *b) {
        return a->scene_class != b->scene_class ? a->scene_class < b->scene_class : faster(*a, *b);
    });
    for (const Result *r : sorted) print_row(*r, int(r - results.data()));
}

std::string results_csv(const std::vector<Result> &results) {
    std::string csv =
        "index,label,scene_class,params,autoscheduler,default,compile_s,rel_l2,status,reason,"
        "ms_per_projection_median,ms_per_projection_min,default_ms_interleaved,time_over_default\n";
    for (size_t i = 0; i < results.size(); i++) {
        const Result &r = results[i];
        char nums[160];
        std::snprintf(nums, sizeof nums, "%.2f,%.3g", r.compile_s, r.rel_l2);
        char times[120];
        std::snprintf(times, sizeof times, "%.4f,%.4f,%.4f,%.4f", r.median_ms, r.min_ms, r.default_median_ms,
                      r.vs_default);
        csv += std::to_string(i) + "," + csv_field(r.candidate.label) + "," + r.scene_class + "," +
               csv_field(params_text(r.candidate.params)) + "," + r.candidate.autoscheduler + "," +
               (r.candidate.is_default ? "1" : "0") + "," + nums + "," + r.status + "," + csv_field(r.reason) + "," +
               times + "\n";
    }
    return csv;
}

}  // namespace gjp::tune
