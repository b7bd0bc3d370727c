# The built-in AOT variants: {gjp-lin, gjp-spl} x {cone, parallel} x
# {CPU-SIMD on host, OpenCL on host-opencl}. Each is one run of the generator
# compiled in generators/; adding a variant costs one Halide compile.
set(GJP_CPU_VECTOR_WIDTH 16 CACHE STRING "Detector rows per SIMD vector in the CPU-SIMD schedule")
set(GJP_OPENCL_TILE "32,4" CACHE STRING "OpenCL work-group tile: rows,cols")
string(REPLACE "," ";" opencl_tile "${GJP_OPENCL_TILE}")
list(GET opencl_tile 0 tile_rows)
list(GET opencl_tile 1 tile_cols)

set(GJP_BACKENDS cpu)
if (GJP_WITH_OPENCL)
  list(APPEND GJP_BACKENDS opencl)
endif ()

include(${PROJECT_SOURCE_DIR}/cmake/GjpTunedSchedules.cmake)

# gjp_builtin_variant(<name> <kernel> <beam> <backend> <form> <schedule> <default params>...):
# one built-in variant, with the tuned schedule of its (scene class, target)
# from schedules/tuned.json where there is one, else the default params.
function(gjp_builtin_variant name kernel beam backend form schedule)
  set(target host)
  if (backend STREQUAL "opencl")
    set(target host-opencl)
  endif ()
  set(identity kernel=${kernel} beam=${beam})
  if (form STREQUAL "column_shared")
    list(APPEND identity column_shared=true)
  endif ()
  gjp_tuned_schedule(${beam}/${form} ${target} gjp-${kernel} tuned_params tuned_autoscheduler)
  set(schedule_params ${ARGN})
  set(autoscheduler "")
  if (tuned_params OR tuned_autoscheduler)
    set(schedule_params ${tuned_params})
    set(autoscheduler ${tuned_autoscheduler})
  endif ()
  if (autoscheduler)
    set(schedule ${autoscheduler})
  endif ()
  gjp_add_variant(${name}
                  GENERATOR gjp_generators
                  MODEL gjp-${kernel} BEAM ${beam} BACKEND ${backend}
                  TARGET ${target} SCHEDULE ${schedule} FORM ${form}
                  AUTOSCHEDULER "${autoscheduler}"
                  PARAMS ${identity} ${schedule_params})
endfunction()

foreach (kernel IN ITEMS lin spl)
  foreach (beam IN ITEMS cone parallel)
    foreach (backend IN LISTS GJP_BACKENDS)
      if (backend STREQUAL "opencl")
        gjp_builtin_variant(gjp_${kernel}_${beam}_${backend} ${kernel} ${beam} opencl generic opencl
                            tile_rows=${tile_rows} tile_cols=${tile_cols})
      else ()
        gjp_builtin_variant(gjp_${kernel}_${beam}_${backend} ${kernel} ${beam} cpu generic cpu_simd
                            vector_width=${GJP_CPU_VECTOR_WIDTH})
      endif ()
    endforeach ()
    # The column-shared form for scenes whose detector rows step along z and
    # where z never drives (circular scans): the runtime prefers it there.
    gjp_builtin_variant(gjp_${kernel}_${beam}_cpu_columns ${kernel} ${beam} cpu column_shared
                        cpu_simd_column_shared vector_width=${GJP_CPU_VECTOR_WIDTH})
  endforeach ()
endforeach ()
