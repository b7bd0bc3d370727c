# `cmake --install build --prefix P`: the runtime library and what it links
# (the built-in variants and their shared Halide runtime), the headers, the
# generator executable, the gjp tool and a CMake package, so that another
# project can find_package(gjp) and gjp_add_projector() its own projector.
include(CMakePackageConfigHelpers)
get_property(gjp_variant_targets GLOBAL PROPERTY GJP_VARIANT_TARGETS)
get_property(gjp_shared_runtime GLOBAL PROPERTY GJP_SHARED_RUNTIME)

install(TARGETS gjp gjp_generators RUNTIME DESTINATION bin)
if (TARGET gjp_image_codec)
  install(TARGETS gjp_image_codec LIBRARY DESTINATION lib/gjp)
endif ()
install(TARGETS gjp_runtime ${gjp_variant_targets} ${gjp_shared_runtime} ARCHIVE DESTINATION lib/gjp)
install(DIRECTORY runtime/include/gjp common/gjp DESTINATION include)
install(FILES docs/scene-format.md docs/scene.schema.json DESTINATION share/gjp)
install(FILES schedules/tuned.json DESTINATION share/gjp OPTIONAL)

# The archives gjp::runtime links, in link order (the runtime first).
set(GJP_INSTALLED_ARCHIVES "")
foreach (t IN LISTS gjp_variant_targets gjp_shared_runtime)
  string(APPEND GJP_INSTALLED_ARCHIVES "\${_gjp_prefix}/lib/gjp/$<TARGET_FILE_NAME:${t}>;")
endforeach ()
configure_file(cmake/gjpConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/gjpConfig.cmake.configured @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gjpConfig.cmake
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/gjpConfig.cmake.configured)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gjpConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gjpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gjpConfigVersion.cmake
              cmake/GjpAddProjector.cmake
        DESTINATION lib/cmake/gjp)
