# The generator executable: compiled once, then run per variant.
#
# The gather instructions' LLVM bitcode (schedules/gather_instructions.h) is
# assembled here and embedded in the generator, so that a change to it
# reruns the variants, and `gjp compile` needs no file beside the generator.
find_program(GJP_LLVM_AS NAMES llvm-as-14 llvm-as HINTS /usr/lib/llvm-14/bin REQUIRED)
set(gather_isas avx2 avx512)
set(gather_bitcode "")
foreach (isa IN LISTS gather_isas)
  set(source ${PROJECT_SOURCE_DIR}/schedules/gather_instructions/${isa}.ll)
  add_custom_command(OUTPUT ${isa}.bc COMMAND ${GJP_LLVM_AS} ${source} -o ${isa}.bc DEPENDS ${source}
                     COMMENT "Assembling the ${isa} gather instructions" VERBATIM)
  list(APPEND gather_bitcode ${CMAKE_CURRENT_BINARY_DIR}/${isa}.bc)
endforeach ()
add_custom_command(OUTPUT gather_bitcode.cpp
                   COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/gather_bitcode.cpp "-DISAS=${gather_isas}"
                           -DDIR=${CMAKE_CURRENT_BINARY_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/GjpEmbedBitcode.cmake
                   DEPENDS ${gather_bitcode} ${PROJECT_SOURCE_DIR}/cmake/GjpEmbedBitcode.cmake VERBATIM)

add_halide_generator(gjp_generators SOURCES gjp_forward_generator.cpp gjp_backward_generator.cpp
                     pencil_forward_generator.cpp voxel_driven_backward_generator.cpp
                     ${CMAKE_CURRENT_BINARY_DIR}/gather_bitcode.cpp)
target_include_directories(gjp_generators PRIVATE ${PROJECT_SOURCE_DIR}/schedules)
target_link_libraries(gjp_generators PRIVATE gjp_common gjp_warnings)
