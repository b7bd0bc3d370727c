// gjp info: the compiled variants (and which of them this CPU runs), and the
// OpenCL platforms and devices.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.h"
#include "gjp/cuda_driver.h"
#include "gjp/opencl_devices.h"
#include "gjp/registry.h"

namespace gjp::cli {

namespace {

// One table, each column as wide as its widest cell.
void print_table(const std::vector<std::vector<std::string>> &rows) {
    std::vector<size_t> width;
    for (const auto &row : rows)
        for (size_t c = 0; c < row.size(); c++) {
            if (width.size() <= c) width.push_back(0);
            width[c] = std::max(width[c], row[c].size());
        }
    for (const auto &row : rows) {
        std::string line = " ";
        for (size_t c = 0; c < row.size(); c++)
            line += " " + row[c] + std::string(c + 1 < row.size() ? width[c] - row[c].size() : 0, ' ');
        std::printf("%s\n", line.c_str());
    }
}

void print_variants(Direction direction) {
    std::vector<std::vector<std::string>> rows = {
        {"name", "model", "geometry", "backend", "form", "block", "isa", "runs here", "schedule", "target"}};
    for (const Variant &v : compiled_variants())
        if (v.direction == direction)
            rows.push_back({v.name, to_string(v.model), to_string(v.beam), to_string(v.backend), to_string(v.form),
                            v.plane_block             ? std::to_string(v.plane_block)
                            : v.form == Form::generic ? "-"
                                                      : "gather",
                            to_string(v.isa),
                            cpu_runs_target(v.target) ? "yes" : "no (CPU lacks " + to_string(v.isa) + ")", v.schedule,
                            v.target});
    print_table(rows);
}

}  // namespace

void register_info(CLI::App &app) {
    app.add_subcommand("info", "list the compiled variants and the OpenCL devices")->callback([] {
        std::printf("Compiled variants:\n");
        print_variants(Direction::forward);
        std::printf("\nCompiled backprojectors (model: the forward model transposed):\n");
        print_variants(Direction::backward);
        const auto devices = opencl_devices();
        std::printf("\nOpenCL devices:%s\n", devices.empty() ? " none found" : "");
        const std::optional<OpenClDevice> &taken = opencl_pipeline_device();
        for (const OpenClDevice &d : devices) {
            const bool is_taken = taken && taken->platform == d.platform && taken->device == d.device;
            std::printf("  %s: %s (%s, %s)%s\n", d.platform.c_str(), d.device.c_str(), d.type.c_str(),
                        d.version.c_str(), is_taken ? ": the OpenCL pipelines run here" : "");
        }
        if (!devices.empty() && !taken)
            std::printf("  (no device for the OpenCL pipelines: %s)\n", opencl_unavailable_reason().c_str());
        // Only a build with CUDA variants asks the driver (GJP_WITH_CUDA).
        const auto &all = compiled_variants();
        if (std::any_of(all.begin(), all.end(), [](const Variant &v) { return v.backend == Backend::cuda; })) {
            const std::string why = cuda_unavailable_reason();
            std::printf("\nCUDA: %s\n",
                        why.empty() ? "a device is there (the CUDA variants can run)" : ("none: " + why).c_str());
        }
    });
}

}  // namespace gjp::cli
