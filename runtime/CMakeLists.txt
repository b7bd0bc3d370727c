# The library users link: scenes, buffers and layouts, the registry of the
# compiled variants, forward projection and backprojection, cross-validation, file I/O.

# The registry's tables, generated from the variant list (variants/).
get_property(GJP_VARIANT_TARGETS GLOBAL PROPERTY GJP_VARIANT_TARGETS)
get_property(GJP_VARIANT_ENTRIES GLOBAL PROPERTY GJP_VARIANT_ENTRIES)
set(variant_headers "")
foreach (v IN LISTS GJP_VARIANT_TARGETS)
  string(APPEND variant_headers "#include \"${v}.h\"\n")
endforeach ()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/variant_headers.inc
     CONTENT "${variant_headers}" @ONLY)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/variant_table.inc
     CONTENT "${GJP_VARIANT_ENTRIES}" @ONLY)

add_library(gjp_runtime STATIC
  src/analytic.cpp
  src/backward.cpp
  src/cross_validation.cpp
  src/forward.cpp
  src/plan.cpp
  src/slabs.cpp
  src/blocked_pair.cpp
  src/mapped_file.cpp
  src/volume_output.cpp
  src/output_files.cpp
  src/image_io.cpp
  src/library_loader.cpp
  src/opencl_devices.cpp
  src/cuda_driver.cpp
  src/phantom.cpp
  src/pipeline_call.cpp
  src/pipeline_geometry.cpp
  src/registry.cpp
  src/scene_analysis.cpp
  src/scene.cpp
  src/scene_file.cpp
  src/voxel_driven.cpp
  src/ramp_filter.cpp
  src/linear_operator.cpp
  src/cgls_in_slabs.cpp
  src/iterative_methods.cpp
  src/sirt_in_slabs.cpp
  src/elementwise.cpp
  src/volume_error.cpp
  src/fdk.cpp)
# The element-wise passes' reductions are vectorised by their omp simd pragmas
# (no OpenMP runtime: the loops run on Halide's thread pool).
set_source_files_properties(src/elementwise.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
# The built-ins' instruction sets (cmake/GjpVariants.cmake), for halide_target_of_isa.
set_source_files_properties(src/registry.cpp PROPERTIES COMPILE_DEFINITIONS
  "GJP_TARGET_SSE41=\"${GJP_TARGET_sse41}\";GJP_TARGET_AVX2=\"${GJP_TARGET_avx2}\";GJP_TARGET_AVX512=\"${GJP_TARGET_avx512}\";GJP_TARGET_OPENCL=\"${GJP_TARGET_opencl}\"")
target_include_directories(gjp_runtime
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(gjp_runtime
  PUBLIC gjp_common OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS}
  PRIVATE ${GJP_VARIANT_TARGETS} Halide::Runtime OpenCL::OpenCL PkgConfig::FFTW3F
          nlohmann_json::nlohmann_json)
# Image files through a module opened on demand (src/image_codec.h says why):
# nothing links OpenImageIO but the module. Without OpenImageIO, TIFF/EXR/PNG
# paths are an Error naming the file.
if (GJP_WITH_OPENIMAGEIO)
  add_library(gjp_image_codec MODULE src/image_codec_oiio.cpp)
  target_link_libraries(gjp_image_codec PRIVATE PkgConfig::OpenImageIO)
  target_link_libraries(gjp_image_codec PRIVATE gjp_warnings)
  target_compile_definitions(gjp_runtime PRIVATE GJP_WITH_OPENIMAGEIO=1
                             GJP_IMAGE_CODEC_BUILD_PATH="$<TARGET_FILE:gjp_image_codec>")
  add_dependencies(gjp_runtime gjp_image_codec)
else ()
  target_compile_definitions(gjp_runtime PRIVATE GJP_WITH_OPENIMAGEIO=0)
endif ()
target_link_libraries(gjp_runtime PRIVATE gjp_warnings)
# Position-independent, so the Python extension (python/) can link it too.
set_target_properties(gjp_runtime PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Analytic projections and the iterative methods' element-wise passes: sqrt
# without errno and if-conversion of the FP selects (no FP traps are used),
# so their loops vectorise. (SART's inverted column sums, a division under a
# test, stayed scalar in the AVX2 clone without it: 7.7% of an iteration's
# samples, S128 about y, Zen 3.)
set_source_files_properties(src/analytic.cpp src/elementwise.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math")
