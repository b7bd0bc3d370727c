# The Python extension gjp._gjp (python/src) and the package around it
# (python/gjp), built by `pip install .` through scikit-build-core
# (pyproject.toml sets GJP_PYTHON). It links the runtime and the built-in
# variants statically, so the wheel needs no gjp library beside it; the gjp
# program and the generator executable travel inside the package (gjp/bin) for
# gjp.compile and for the tests' comparisons against the CLI.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE nanobind_found)
if (NOT nanobind_found EQUAL 0)
  message(FATAL_ERROR "GJP_PYTHON needs nanobind for ${Python_EXECUTABLE} (pip install nanobind)")
endif ()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_gjp NB_STATIC src/gjp_module.cpp)
target_link_libraries(_gjp PRIVATE gjp_runtime gjp_variant_compiler)
target_link_libraries(_gjp PRIVATE gjp_warnings)
# The generator executable and the gjp program sit in gjp/bin beside the module.
set_target_properties(_gjp PROPERTIES INSTALL_RPATH "$ORIGIN")

install(TARGETS _gjp LIBRARY DESTINATION gjp COMPONENT python)
install(TARGETS gjp gjp_generators RUNTIME DESTINATION gjp/bin COMPONENT python)
if (TARGET gjp_image_codec)
  install(TARGETS gjp_image_codec LIBRARY DESTINATION gjp/lib/gjp COMPONENT python)
endif ()
install(FILES ${PROJECT_SOURCE_DIR}/schedules/tuned.json DESTINATION gjp/share/gjp COMPONENT python OPTIONAL)
