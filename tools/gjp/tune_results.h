#pragma once
// gjp tune's results: one row per candidate, the choice per scene class, and
// the files they go to (the run's CSV and JSON, schedules/tuned.json).
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tune_candidates.h"

namespace gjp::tune {

struct Result {
    Candidate candidate;
    std::string scene_class, function_name, status = "rejected", reason, library_dir;
    double compile_s = 0.0, rel_l2 = -1.0, median_ms = 0.0, min_ms = 0.0;
    // The default of the class timed in alternation with this candidate, and
    // the candidate's median over it: on a shared machine the load changes
    // from one candidate to the next, the ratio of interleaved runs much less.
    double default_median_ms = 0.0, vs_default = 0.0;
};

// The last line of a compiler or run error that says what went wrong.
std::string short_reason(const std::string &what);

// The Markdown table of candidates on stdout.
void print_header();
void print_row(const Result &r, int index);

// Per scene class, the fastest candidate that agrees (by the interleaved
// ratio where the default ran, else by time); the default stays unless a
// candidate beats it by more than min_gain. `defaults` receives the defaults.
std::map<std::string, const Result *> choose_per_scene_class(const std::vector<Result> &results, double min_gain,
                                                             std::map<std::string, const Result *> &defaults);
// The agreeing candidates, per scene class, fastest first, as table rows.
void print_agreeing(const std::vector<Result> &results);

nlohmann::json to_json(const Result &r);
std::string results_csv(const std::vector<Result> &results);

// Replaces the entries of the same (scene class, target, model) in the tuning
// file by the chosen ones, keeping every other entry.
void update_tuned_file(const std::string &path, const std::vector<nlohmann::json> &chosen);

}  // namespace gjp::tune
