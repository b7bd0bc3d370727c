# libFuzzer target over the scene parsers (GJP_FUZZ=ON, clang only): see
# scripts/fuzz.sh. It compiles only the runtime sources it exercises, so it
# builds without the Halide pipelines:  ninja fuzz_scene_parsers
if (NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GJP_FUZZ needs clang's libFuzzer: configure with "
                      "-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14")
endif ()

set(gjp_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                   -fno-omit-frame-pointer -g -O1)
add_executable(fuzz_scene_parsers
  fuzz_scene_parsers.cpp
  ${PROJECT_SOURCE_DIR}/runtime/src/scene.cpp
  ${PROJECT_SOURCE_DIR}/runtime/src/pipeline_geometry.cpp)
target_include_directories(fuzz_scene_parsers PRIVATE ${PROJECT_SOURCE_DIR}/runtime/include)
target_compile_options(fuzz_scene_parsers PRIVATE ${gjp_fuzz_flags})
target_link_libraries(fuzz_scene_parsers PRIVATE gjp_common gjp_warnings)
target_link_options(fuzz_scene_parsers PRIVATE ${gjp_fuzz_flags})

# The seed corpus as a regression test (every seed once, no mutation).
add_test(NAME fuzz_scene_parsers_seeds
         COMMAND fuzz_scene_parsers -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(fuzz_scene_parsers_seeds PROPERTIES LABELS fuzz)
