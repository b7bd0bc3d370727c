# The gjp program: one subcommand per cmd_*.cpp.
add_subdirectory(baselines)
add_executable(gjp
  gjp/main.cpp
  gjp/cli.cpp
  gjp/cmd_info.cpp
  gjp/cmd_phantom.cpp
  gjp/cmd_project.cpp
  gjp/cmd_backproject.cpp
  gjp/cmd_demo.cpp
  gjp/cmd_analytic.cpp
  gjp/cmd_bench.cpp
  gjp/cmd_reconstruct.cpp)
target_link_libraries(gjp PRIVATE gjp_runtime gjp_baselines CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(gjp PRIVATE -Wall -Wextra)
