# The built-in AOT variants: {gjp-lin, gjp-spl} x {cone, parallel} x
# {CPU-SIMD on host, OpenCL on host-opencl}, each with its matched
# backprojector (gjp_backward). Each is one run of the generator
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
# GJP_WITH_CUDA: Halide's cuda feature beside OpenCL, with the same GPU
# schedule (schedules/opencl.h is a gpu_tile schedule for any GPU feature).
if (GJP_WITH_CUDA)
  list(APPEND GJP_BACKENDS cuda)
endif ()

include(${PROJECT_SOURCE_DIR}/cmake/GjpTunedSchedules.cmake)

# gjp_builtin_variant(<name> <kernel> <beam> <backend> <form> <schedule> <default params>...):
# one built-in variant, with the tuned schedule of its (scene class, target)
# from schedules/tuned.json where there is one, else the default params.
set(target_of_cpu host)
set(target_of_opencl host-opencl)
set(target_of_cuda host-cuda)

function(gjp_builtin_variant name kernel beam backend form schedule)
  set(target ${target_of_${backend}})
  set(identity kernel=${kernel} beam=${beam})
  if (form STREQUAL "column_shared")
    list(APPEND identity column_shared=true)
  endif ()
  # plane_block names the variant (the scenes it admits), not its schedule:
  # it stays whatever the tuned entry says.
  set(schedule_params "")
  foreach (param IN LISTS ARGN)
    if (param MATCHES "^plane_block=")
      list(APPEND identity ${param})
    else ()
      list(APPEND schedule_params ${param})
    endif ()
  endforeach ()
  gjp_tuned_schedule(${beam}/${form} ${target} gjp-${kernel} tuned_params tuned_autoscheduler)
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
      if (backend STREQUAL "cpu")
        set(schedule cpu_simd)
        set(default_params vector_width=${GJP_CPU_VECTOR_WIDTH})
      else ()
        set(schedule opencl)  # a gpu_tile schedule, for OpenCL and CUDA alike
        set(default_params tile_rows=${tile_rows} tile_cols=${tile_cols})
      endif ()
      gjp_builtin_variant(gjp_${kernel}_${beam}_${backend} ${kernel} ${beam} ${backend} generic ${schedule}
                          ${default_params})
      # Its matched transpose (the backprojector of the same model).
      gjp_add_variant(gjp_${kernel}_${beam}_${backend}_backward
                      GENERATOR gjp_generators GENERATOR_NAME gjp_backward DIRECTION backward
                      MODEL gjp-${kernel} BEAM ${beam} BACKEND ${backend}
                      TARGET ${target_of_${backend}} SCHEDULE ${schedule}_backward
                      PARAMS kernel=${kernel} beam=${beam} ${default_params})
    endforeach ()
    # The column-shared form for scenes whose detector rows step along one
    # volume axis that never drives (circular and helical scans about any
    # axis, after the runtime's relabelling): the runtime prefers it there.
    # Blocks of 8 sampling planes admit cones to about 11 degrees; cone beams
    # also get blocks of 4 and 2 (to about 26 and 70 degrees: C-arm and
    # dental CBCT). Listed largest block first: the runtime takes the first
    # that admits the scene.
    gjp_builtin_variant(gjp_${kernel}_${beam}_cpu_columns ${kernel} ${beam} cpu column_shared
                        cpu_simd_column_shared vector_width=${GJP_CPU_VECTOR_WIDTH})
    if (beam STREQUAL "cone")
      foreach (block IN ITEMS 4 2)
        gjp_builtin_variant(gjp_${kernel}_${beam}_cpu_columns${block} ${kernel} ${beam} cpu column_shared
                            cpu_simd_column_shared vector_width=${GJP_CPU_VECTOR_WIDTH} plane_block=${block})
      endforeach ()
    endif ()
    # ... and its transpose, for the same scenes.
    gjp_add_variant(gjp_${kernel}_${beam}_cpu_columns_backward
                    GENERATOR gjp_generators GENERATOR_NAME gjp_backward DIRECTION backward
                    MODEL gjp-${kernel} BEAM ${beam} BACKEND cpu FORM column_shared
                    TARGET host SCHEDULE cpu_simd_backward_column_shared
                    PARAMS kernel=${kernel} beam=${beam} column_shared=true vector_width=${GJP_CPU_VECTOR_WIDTH})
  endforeach ()
endforeach ()

# Pencil-beam baselines (Siddon's intersection lengths): one ray per pixel and
# 2 x 2 rays per pixel, same targets and schedules as GJP's generic form.
foreach (oversample IN ITEMS 1 2)
  if (oversample EQUAL 1)
    set(model pencil)
    set(stem pencil)
  else ()
    set(model pencil-2x2)
    set(stem pencil2x2)
  endif ()
  foreach (beam IN ITEMS cone parallel)
    foreach (backend IN LISTS GJP_BACKENDS)
      if (backend STREQUAL "opencl" OR backend STREQUAL "cuda")
        set(target host-${backend})
        set(schedule opencl)
        set(schedule_params tile_rows=${tile_rows} tile_cols=${tile_cols})
      else ()
        set(target host)
        set(schedule cpu_simd)
        set(schedule_params vector_width=${GJP_CPU_VECTOR_WIDTH})
      endif ()
      gjp_add_variant(${stem}_${beam}_${backend}
                      GENERATOR gjp_generators GENERATOR_NAME pencil_forward
                      MODEL ${model} BEAM ${beam} BACKEND ${backend}
                      TARGET ${target} SCHEDULE ${schedule}
                      PARAMS oversample=${oversample} beam=${beam} ${schedule_params})
      gjp_add_variant(${stem}_${beam}_${backend}_backward
                      GENERATOR gjp_generators GENERATOR_NAME gjp_backward DIRECTION backward
                      MODEL ${model} BEAM ${beam} BACKEND ${backend}
                      TARGET ${target} SCHEDULE ${schedule}_backward
                      PARAMS model=pencil oversample=${oversample} beam=${beam} ${schedule_params})
    endforeach ()
  endforeach ()
endforeach ()

# The voxel-driven backprojector (a gather with the cone-beam distance
# weight; FDK's backprojection), cone and parallel, on each backend. One
# generator serves both beams: the geometry table the runtime prepares
# carries the difference, so BEAM only tells the registry.
set(GJP_VOXEL_DRIVEN_VECTOR_WIDTH 8 CACHE STRING "Voxels along z per SIMD vector in the voxel-driven backprojector")
set(GJP_VOXEL_DRIVEN_OPENCL_TILE "32,4" CACHE STRING "OpenCL work-group tile of the voxel-driven backprojector: z,y")
string(REPLACE "," ";" vd_tile "${GJP_VOXEL_DRIVEN_OPENCL_TILE}")
list(GET vd_tile 0 vd_tile_z)
list(GET vd_tile 1 vd_tile_y)
foreach (beam IN ITEMS cone parallel)
  foreach (backend IN LISTS GJP_BACKENDS)
    if (NOT backend STREQUAL "cpu")
      set(target host-${backend})
      set(schedule voxel_driven_opencl)
      set(schedule_params tile_z=${vd_tile_z} tile_y=${vd_tile_y})
    else ()
      set(target host)
      set(schedule voxel_driven_cpu_simd)
      set(schedule_params vector_width=${GJP_VOXEL_DRIVEN_VECTOR_WIDTH})
    endif ()
    gjp_add_variant(voxel_driven_${beam}_${backend}
                    GENERATOR gjp_generators GENERATOR_NAME voxel_driven_backward DIRECTION backward
                    MODEL voxel-driven BEAM ${beam} BACKEND ${backend}
                    TARGET ${target} SCHEDULE ${schedule}
                    PARAMS ${schedule_params})
  endforeach ()
endforeach ()
