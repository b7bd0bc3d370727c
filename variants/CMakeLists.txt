# The built-in AOT variants: {gjp-lin, gjp-spl} x {cone, parallel} x
# {CPU-SIMD on host, OpenCL on host-opencl}. Each is one run of the generator
# compiled in generators/; adding a variant costs one Halide compile.
set(GJP_BACKENDS cpu)
if (GJP_WITH_OPENCL)
  list(APPEND GJP_BACKENDS opencl)
endif ()

foreach (kernel IN ITEMS lin spl)
  foreach (beam IN ITEMS cone parallel)
    foreach (backend IN LISTS GJP_BACKENDS)
      if (backend STREQUAL "opencl")
        set(target host-opencl)
        set(schedule opencl)
      else ()
        set(target host)
        set(schedule cpu_simd)
      endif ()
      gjp_add_variant(gjp_${kernel}_${beam}_${backend}
                      GENERATOR gjp_generators
                      MODEL gjp-${kernel} BEAM ${beam} BACKEND ${backend}
                      TARGET ${target} SCHEDULE ${schedule}
                      PARAMS kernel=${kernel} beam=${beam})
    endforeach ()
  endforeach ()
endforeach ()
