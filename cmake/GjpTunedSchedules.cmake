# The schedules chosen by `gjp tune` (schedules/tuned.json), read at configure
# time so that the built-in variants use them:
#   {"schedules": [{"scene_class": "cone/column_shared", "target": "avx2",
#                   "model": "gjp-lin", "params": {"vector_width": "16", ...},
#                   "autoscheduler": "", "ms_per_projection": ..., ...}]}
# "target" is the instruction set (avx2, avx512) or the GPU backend (opencl):
# a schedule tuned on one ISA is never applied to another.
# GJP_USE_TUNED_SCHEDULES=OFF keeps the defaults of variants/CMakeLists.txt.
option(GJP_USE_TUNED_SCHEDULES "Take the built-in variants' schedules from schedules/tuned.json" ON)
set(GJP_TUNED_SCHEDULES_FILE "${PROJECT_SOURCE_DIR}/schedules/tuned.json"
    CACHE FILEPATH "The schedules chosen by gjp tune")

set(gjp_tuned_json "")
if (GJP_USE_TUNED_SCHEDULES AND EXISTS "${GJP_TUNED_SCHEDULES_FILE}")
  # A new tuning result re-runs the configuration.
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${GJP_TUNED_SCHEDULES_FILE}")
  file(READ "${GJP_TUNED_SCHEDULES_FILE}" gjp_tuned_json)
  string(JSON gjp_tuned_count ERROR_VARIABLE gjp_tuned_error LENGTH "${gjp_tuned_json}" schedules)
  if (gjp_tuned_error)
    message(FATAL_ERROR "${GJP_TUNED_SCHEDULES_FILE}: no \"schedules\" list (${gjp_tuned_error})")
  endif ()
endif ()

# gjp_tuned_schedule(<scene_class> <target> <model> <params_var> <autoscheduler_var>)
# Sets <params_var> to the tuned entry's params as k=v (a list) and
# <autoscheduler_var> to its autoscheduler ("" for a manual schedule), or
# leaves both empty when there is no entry for the class and target. An entry
# of the same model wins; else an entry of another model of the class (the
# schedule of a class transfers between kernels: they differ in the weights'
# arithmetic only). The params that name the variant itself (kernel, beam,
# column_shared, driving_axes) are never taken from the file.
function(gjp_tuned_schedule scene_class target model params_var autoscheduler_var)
  set(${params_var} "" PARENT_SCOPE)
  set(${autoscheduler_var} "" PARENT_SCOPE)
  if (NOT gjp_tuned_json OR gjp_tuned_count EQUAL 0)
    return ()
  endif ()
  set(best -1)
  math(EXPR last "${gjp_tuned_count} - 1")
  foreach (i RANGE ${last})
    string(JSON c GET "${gjp_tuned_json}" schedules ${i} scene_class)
    string(JSON t GET "${gjp_tuned_json}" schedules ${i} target)
    string(JSON m GET "${gjp_tuned_json}" schedules ${i} model)
    if (c STREQUAL scene_class AND t STREQUAL target)
      if (m STREQUAL model OR best EQUAL -1)
        set(best ${i})
      endif ()
      if (m STREQUAL model)
        break ()
      endif ()
    endif ()
  endforeach ()
  if (best EQUAL -1)
    return ()
  endif ()
  set(params "")
  string(JSON n LENGTH "${gjp_tuned_json}" schedules ${best} params)
  if (n GREATER 0)
    math(EXPR last_param "${n} - 1")
    foreach (k RANGE ${last_param})
      string(JSON key MEMBER "${gjp_tuned_json}" schedules ${best} params ${k})
      string(JSON value GET "${gjp_tuned_json}" schedules ${best} params ${key})
      if (NOT key MATCHES "^(kernel|beam|column_shared|driving_axes)$")
        list(APPEND params "${key}=${value}")
      endif ()
    endforeach ()
  endif ()
  string(JSON a ERROR_VARIABLE no_autoscheduler GET "${gjp_tuned_json}" schedules ${best} autoscheduler)
  if (no_autoscheduler)
    set(a "")
  endif ()
  message(STATUS "gjp: ${scene_class} ${target} ${model}: tuned schedule ${a} ${params}")
  set(${params_var} "${params}" PARENT_SCOPE)
  set(${autoscheduler_var} "${a}" PARENT_SCOPE)
endfunction()
