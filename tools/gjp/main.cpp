// gjp: the command-line front end of the runtime library. Each subcommand
// lives in its own cmd_*.cpp and registers itself here.
#include <cstdio>

#include "cli.h"

int main(int argc, char **argv) {
    CLI::App app{"gjp: the Generalized Joseph Projector (Dittmann 2016), compiled with Halide"};
    app.require_subcommand(1);
    gjp::cli::register_info(app);
    gjp::cli::register_phantom(app);
    gjp::cli::register_project(app);
    gjp::cli::register_compare(app);
    gjp::cli::register_backproject(app);
    gjp::cli::register_validate_and_demo(app);
    gjp::cli::register_analytic(app);
    gjp::cli::register_bench(app);
    gjp::cli::register_reconstruct(app);
    gjp::cli::register_compile(app);
    gjp::cli::register_specialise(app);
    gjp::cli::register_tune(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError &e) {
        return app.exit(e);
    } catch (const gjp::Error &e) {
        std::fprintf(stderr, "gjp: error: %s\n", e.what());
        return 1;
    }
    return gjp::cli::exit_status;
}
