# gjp_add_variant(NAME MODEL ... GENERATOR ... [GENERATOR_NAME gjp_forward]
#                 [DIRECTION forward|backward] BEAM ... BACKEND ... TARGET ...
#                 SCHEDULE ... [FORM generic|column_shared]
#                 [AUTOSCHEDULER Mullapudi2016|Adams2019|Li2018] PARAMS ...)
#
# Emits one AOT variant (one generated pipeline: algorithm + parameters +
# schedule + target) and records it for the runtime's registry. All variants
# share one Halide runtime, made by the first one (OpenCL is a union feature,
# so the shared runtime gains OpenCL support when any variant needs it).
# The registry's entries and the variant targets are collected in global
# properties (read back by runtime/CMakeLists.txt).
# The Halide targets of the built-ins' instruction sets (variants/CMakeLists.txt):
# named, never `host`, so that what a build makes runs on any x86-64 CPU.
set(GJP_TARGET_sse41 x86-64-linux-sse41)
set(GJP_TARGET_avx2 x86-64-linux-avx-avx2-f16c-fma-sse41)
set(GJP_TARGET_avx512 x86-64-linux-avx-avx2-avx512-avx512_skylake-f16c-fma-sse41)
set(GJP_TARGET_opencl ${GJP_TARGET_avx2}-opencl)
# CUDA: PTX for compute capability 7.0 (Volta and later; today's drivers no
# longer JIT Halide's default, sm_20) and large_buffers, since volumes past
# 2 GiB (S1024: 4 GiB with its border) are ordinary on a GPU.
set(GJP_CUDA_FEATURES "cuda_capability_70-large_buffers" CACHE STRING
    "Halide target features of the CUDA variants, '-'-separated (after x86-64-linux-avx2...-cuda)")
set(GJP_TARGET_cuda ${GJP_TARGET_avx2}-cuda-${GJP_CUDA_FEATURES})

set_property(GLOBAL PROPERTY GJP_VARIANT_ENTRIES "")
set_property(GLOBAL PROPERTY GJP_VARIANT_TARGETS "")
set_property(GLOBAL PROPERTY GJP_SHARED_RUNTIME "")

function(gjp_add_variant NAME)
  cmake_parse_arguments(ARG "" "MODEL;GENERATOR;GENERATOR_NAME;DIRECTION;BEAM;TARGET;BACKEND;SCHEDULE;FORM;AUTOSCHEDULER" "PARAMS" ${ARGN})
  if (NOT ARG_FORM)
    set(ARG_FORM generic)
  endif ()
  if (NOT ARG_GENERATOR_NAME)
    set(ARG_GENERATOR_NAME gjp_forward)
  endif ()
  if (NOT ARG_DIRECTION)
    set(ARG_DIRECTION forward)
  endif ()
  # The column-shared forward form's block of sampling planes (the
  # generator's default, 8, unless PARAMS name one), for the registry.
  set(plane_block 0)
  if (ARG_FORM STREQUAL "column_shared" AND ARG_DIRECTION STREQUAL "forward")
    set(plane_block 8)
    foreach (param IN LISTS ARG_PARAMS)
      if (param MATCHES "^plane_block=([0-9]+)$")
        set(plane_block ${CMAKE_MATCH_1})
      endif ()
    endforeach ()
  endif ()
  # The axes it lets drive (the generator's driving_axes, "xyz" unless
  # PARAMS name fewer), for the registry: one flag per axis.
  set(driving_axes xyz)
  foreach (param IN LISTS ARG_PARAMS)
    if (param MATCHES "^driving_axes=([xyz]+)$")
      set(driving_axes ${CMAKE_MATCH_1})
    endif ()
  endforeach ()
  set(may_drive "")
  foreach (axis IN ITEMS x y z)
    string(FIND "${driving_axes}" ${axis} at)
    if (at EQUAL -1)
      list(APPEND may_drive false)
    else ()
      list(APPEND may_drive true)
    endif ()
  endforeach ()
  string(REPLACE ";" ", " may_drive "${may_drive}")
  get_property(shared_runtime GLOBAL PROPERTY GJP_SHARED_RUNTIME)
  set(runtime_args "")
  if (shared_runtime)
    set(runtime_args USE_RUNTIME ${shared_runtime})
  endif ()
  set(autoscheduler_args "")
  if (ARG_AUTOSCHEDULER)
    set(autoscheduler_args AUTOSCHEDULER Halide::${ARG_AUTOSCHEDULER})
  endif ()
  add_halide_library(${NAME} FROM ${ARG_GENERATOR}
                     GENERATOR ${ARG_GENERATOR_NAME}
                     FUNCTION_NAME ${NAME}
                     TARGETS ${ARG_TARGET}
                     PARAMS ${ARG_PARAMS}
                     ${runtime_args}
                     ${autoscheduler_args}
                     STMT ${NAME}_stmt
                     ASSEMBLY ${NAME}_asm)
  if (NOT shared_runtime)
    set_property(GLOBAL PROPERTY GJP_SHARED_RUNTIME ${NAME}.runtime)
  endif ()
  # The kinds as the runtime's enumerators (common/gjp/variant_kinds.h): a
  # name the runtime does not know fails its compile.
  string(REPLACE "-" "_" model_enumerator "${ARG_MODEL}")
  set_property(GLOBAL APPEND_STRING PROPERTY GJP_VARIANT_ENTRIES
    "GJP_VARIANT(${NAME}, Model::${model_enumerator}, BeamKind::${ARG_BEAM}, Backend::${ARG_BACKEND}, \"${ARG_SCHEDULE}\", Form::${ARG_FORM}, Direction::${ARG_DIRECTION}, ${plane_block}, {${may_drive}})\n")
  set_property(GLOBAL APPEND PROPERTY GJP_VARIANT_TARGETS ${NAME})
endfunction()
