# gjp_add_variant(NAME ... MODEL ... GENERATOR ... TARGET ... PARAMS ...)
#
# Emits one AOT variant (one generated pipeline: algorithm + parameters +
# schedule + target) and records it for the runtime's registry. All variants
# share one Halide runtime, made by the first one (OpenCL is a union feature,
# so the shared runtime gains OpenCL support when any variant needs it).
set(GJP_VARIANT_ENTRIES "" CACHE INTERNAL "")
set(GJP_VARIANT_TARGETS "" CACHE INTERNAL "")
set(GJP_SHARED_RUNTIME "" CACHE INTERNAL "")

function(gjp_add_variant NAME)
  cmake_parse_arguments(ARG "" "MODEL;GENERATOR;BEAM;TARGET;BACKEND;SCHEDULE" "PARAMS" ${ARGN})
  set(runtime_args "")
  if (GJP_SHARED_RUNTIME)
    set(runtime_args USE_RUNTIME ${GJP_SHARED_RUNTIME})
  endif ()
  add_halide_library(${NAME} FROM ${ARG_GENERATOR}
                     GENERATOR gjp_forward
                     FUNCTION_NAME ${NAME}
                     TARGETS ${ARG_TARGET}
                     PARAMS ${ARG_PARAMS}
                     ${runtime_args}
                     STMT ${NAME}_stmt
                     ASSEMBLY ${NAME}_asm)
  if (NOT GJP_SHARED_RUNTIME)
    set(GJP_SHARED_RUNTIME ${NAME}.runtime CACHE INTERNAL "")
  endif ()
  set(GJP_VARIANT_ENTRIES
      "${GJP_VARIANT_ENTRIES}GJP_VARIANT(${NAME}, \"${ARG_MODEL}\", \"${ARG_BEAM}\", \"${ARG_BACKEND}\", \"${ARG_TARGET}\", \"${ARG_SCHEDULE}\")\n"
      CACHE INTERNAL "")
  set(GJP_VARIANT_TARGETS ${GJP_VARIANT_TARGETS} ${NAME} CACHE INTERNAL "")
endfunction()
