# Compiles variants outside CMake (gjp compile, gjp tune): runs the generator
# executable, whose build-tree path is baked in (an installed gjp finds the one
# installed beside it; GJP_GENERATOR overrides both).
add_library(gjp_variant_compiler STATIC gjp/variant_compiler.cpp gjp/scene_compiler.cpp)
target_include_directories(gjp_variant_compiler PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/gjp)
target_link_libraries(gjp_variant_compiler PUBLIC gjp_runtime nlohmann_json::nlohmann_json)
target_compile_definitions(gjp_variant_compiler PRIVATE
  GJP_GENERATOR_BUILD_PATH="$<TARGET_FILE:gjp_generators>"
  GJP_HALIDE_PLUGIN_DIR="/usr/lib/x86_64-linux-gnu/halide14"
  GJP_SOURCE_TUNING_FILE="${GJP_TUNED_SCHEDULES_FILE}")
target_link_libraries(gjp_variant_compiler PRIVATE gjp_warnings)
set_target_properties(gjp_variant_compiler PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_dependencies(gjp_variant_compiler gjp_generators)

# The gjp program: one subcommand per cmd_*.cpp.
add_subdirectory(baselines)
add_executable(gjp
  gjp/main.cpp
  gjp/cli.cpp
  gjp/machine.cpp
  gjp/memory_limit.cpp
  gjp/ranks.cpp
  # one file per subcommand
  gjp/cmd_analytic.cpp
  gjp/cmd_backproject.cpp
  gjp/cmd_bench.cpp
  gjp/cmd_check.cpp
  gjp/cmd_compare.cpp
  gjp/cmd_compile.cpp
  gjp/cmd_demo.cpp
  gjp/cmd_info.cpp
  gjp/cmd_phantom.cpp
  gjp/cmd_project.cpp
  gjp/cmd_reconstruct.cpp
  gjp/cmd_specialise.cpp
  gjp/cmd_tune.cpp
  gjp/cmd_validate.cpp
  # what the subcommands share
  gjp/bench_inputs.cpp
  gjp/bench_rows.cpp
  gjp/bench_rtk.cpp
  gjp/tune_candidates.cpp
  gjp/tune_results.cpp
  gjp/variant_checker.cpp
  gjp/variant_runs.cpp)
target_link_libraries(gjp PRIVATE gjp_runtime gjp_baselines gjp_variant_compiler CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(gjp PRIVATE gjp_warnings)
# MPI ranks (tools/gjp/ranks.h) where it is found (the top-level
# CMakeLists.txt looks); one process otherwise.
if (GJP_WITH_MPI AND MPI_CXX_FOUND)
  target_link_libraries(gjp PRIVATE MPI::MPI_CXX)
  target_compile_definitions(gjp PRIVATE GJP_WITH_MPI=1)
else ()
  target_compile_definitions(gjp PRIVATE GJP_WITH_MPI=0)
endif ()
# The installed gjp opens the image codec module from ../lib/gjp.
set_target_properties(gjp PROPERTIES INSTALL_RPATH "$ORIGIN/../lib/gjp")
target_compile_definitions(gjp PRIVATE GJP_TUNED_SCHEDULES_DEFAULT="${GJP_TUNED_SCHEDULES_FILE}")
