# The generator executable: compiled once, then run per variant.
add_halide_generator(gjp_generators SOURCES gjp_forward_generator.cpp gjp_backward_generator.cpp
                     pencil_forward_generator.cpp voxel_driven_backward_generator.cpp)
target_link_libraries(gjp_generators PRIVATE gjp_common gjp_warnings)
