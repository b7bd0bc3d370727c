// gjp: the command-line front end of the runtime library. Each subcommand
// lives in its own cmd_*.cpp and registers itself here.
#include <malloc.h>

#include <climits>
#include <cstdio>

#include "cli.h"
#include "ranks.h"

int main(int argc, char **argv) {
    gjp::cli::Ranks::start(argc, argv);
    // Ctrl-C, mpirun's SIGTERM and a file-size limit leave no temporary files.
    gjp::remove_unfinished_files_on_signals();
    // Pipelines allocate their scratch buffers on every call (the matched
    // backprojector's four partial volumes: 4 x 69 MB at S256). glibc serves
    // blocks that large with fresh mmap()s, whose page faults and zeroing
    // took a quarter of a SART update at S256 (24 views: 13.4 s, 10.2 s from
    // the heap). Served from the heap, and kept there, they are reused.
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
    CLI::App app{"gjp: the Generalized Joseph Projector (Dittmann 2016), compiled with Halide"};
    app.require_subcommand(1);
    app.add_flag("-v,--verbose", gjp::cli::verbose,
                 "report the time of each phase (start-up, reading, pipelines, writing)");
    gjp::cli::register_info(app);
    gjp::cli::register_phantom(app);
    gjp::cli::register_project(app);
    gjp::cli::register_compare(app);
    gjp::cli::register_backproject(app);
    gjp::cli::register_validate(app);
    gjp::cli::register_demo(app);
    gjp::cli::register_analytic(app);
    gjp::cli::register_bench(app);
    gjp::cli::register_reconstruct(app);
    gjp::cli::register_compile(app);
    gjp::cli::register_specialise(app);
    gjp::cli::register_tune(app);
    gjp::cli::register_check(app);
    using gjp::cli::Ranks;
    // Under mpirun only the commands that split their work run; the others
    // would repeat it on every rank.
    app.parse_complete_callback([&app] {
        if (gjp::cli::verbose)
            std::fprintf(stderr, "gjp: %-28s %8.2f ms\n", "start-up (to main)", 1e3 * gjp::cli::seconds_before_main());
        if (Ranks::size() > 1)
            for (const CLI::App *sub : app.get_subcommands())
                if (sub->get_name() != "project" && sub->get_name() != "backproject" &&
                    sub->get_name() != "reconstruct")
                    throw gjp::Error(
                        "gjp " + sub->get_name() +
                        " runs as one process; under mpirun gjp runs project, backproject and reconstruct");
    });
    int status = 0;
    try {
        app.parse(argc, argv);
        status = gjp::cli::exit_status;
    } catch (const CLI::ParseError &e) {
        status = app.exit(e);
    } catch (const gjp::Error &e) {
        if (Ranks::size() > 1) {
            // One rank's error ends them all: the others would wait for it.
            std::fprintf(stderr, "gjp: error (rank %d of %d): %s\n", Ranks::rank(), Ranks::size(), e.what());
            Ranks::abort(1);
        }
        std::fprintf(stderr, "gjp: error: %s\n", e.what());
        status = 1;
    }
    Ranks::finish();
    return status;
}
