# Hand-written reference points for the benchmark (no Halide): the plain C++
# loop of Algorithm 1, and the hand-written SIMD kernel of the column-shared case.
add_library(gjp_baselines STATIC plain_loop.cpp)
target_include_directories(gjp_baselines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gjp_baselines PUBLIC gjp_runtime OpenMP::OpenMP_CXX gjp_hand_simd PRIVATE gjp_warnings)
# What a competent engineer compiles a hot loop with: -O3, AVX2 + FMA
# (x86-64-v3, which every CPU the project targets runs: -march=native on an
# AVX-512 build machine made a gjp that died on AVX2 ones); no errno from
# floor, no FP traps, so the sampling loop can vectorise.
target_compile_options(gjp_baselines PRIVATE -O3 -march=x86-64-v3
                       -fno-math-errno -fno-trapping-math)
# The SIMD kernels carry their own target attributes (AVX2 + FMA, AVX-512F) and
# are picked at run time: no -march=native, so one binary runs on either CPU.
add_library(gjp_hand_simd STATIC hand_simd.cpp)
target_include_directories(gjp_hand_simd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gjp_hand_simd PUBLIC gjp_runtime OpenMP::OpenMP_CXX PRIVATE gjp_warnings)
target_compile_options(gjp_hand_simd PRIVATE -O3 -fno-math-errno -fno-trapping-math)
