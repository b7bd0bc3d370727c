// gjp info: the compiled variants and the OpenCL platforms and devices.
#include <cstdio>

#include "cli.h"
#include "gjp/opencl_devices.h"
#include "gjp/registry.h"

namespace gjp::cli {

void register_info(CLI::App &app) {
    app.add_subcommand("info", "list the compiled variants and the OpenCL devices")->callback([] {
        std::printf("Compiled variants:\n  %-26s %-8s %-15s %-7s %-9s %s\n", "name", "model", "geometry",
                    "backend", "schedule", "target");
        for (const Variant &v : builtin_variants())
            std::printf("  %-26s %-8s %-15s %-7s %-9s %s\n", v.name.c_str(), v.model.c_str(),
                        to_string(v.beam), v.backend.c_str(), v.schedule.c_str(), v.target.c_str());
        std::printf("\nCompiled backprojectors (model: the forward model transposed):\n");
        for (const Variant &v : builtin_backprojectors())
            std::printf("  %-26s %-8s %-15s %-7s %-9s %s\n", v.name.c_str(), v.model.c_str(),
                        to_string(v.beam), v.backend.c_str(), v.schedule.c_str(), v.target.c_str());
        const auto devices = opencl_devices();
        std::printf("\nOpenCL devices:%s\n", devices.empty() ? " none found" : "");
        for (const OpenClDevice &d : devices)
            std::printf("  %s: %s (%s, %s)\n", d.platform.c_str(), d.device.c_str(), d.type.c_str(),
                        d.version.c_str());
    });
}

}  // namespace gjp::cli
