# Hand-written reference points for the benchmark (no Halide): the plain C++
# loop of Algorithm 1.
add_library(gjp_baselines STATIC plain_loop.cpp)
target_include_directories(gjp_baselines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gjp_baselines PUBLIC gjp_runtime OpenMP::OpenMP_CXX)
# What a competent engineer compiles a hot loop with: -O3, this CPU's ISA;
# no errno from floor, no FP traps, so the sampling loop can vectorise.
target_compile_options(gjp_baselines PRIVATE -Wall -Wextra -O3 -march=native
                       -fno-math-errno -fno-trapping-math)
