# gjp_add_projector(NAME SCENE scene.json [TARGETS host [host-opencl]])
#
# AOT-generates a scene's own projector at the consumer's build time, with the
# installed `gjp compile`, and makes NAME a library target to link: the C
# function NAME (NAME_<target> with several targets; '-' becomes '_') and its
# header NAME.h, with the definition NAME_MANIFEST (the manifest's path) for
# gjp::linked_variant(). Links gjp::runtime.
function(gjp_add_projector NAME)
  cmake_parse_arguments(ARG "" "SCENE" "TARGETS" ${ARGN})
  if (NOT ARG_SCENE)
    message(FATAL_ERROR "gjp_add_projector(${NAME}): SCENE scene.json is required")
  endif ()
  if (NOT ARG_TARGETS)
    set(ARG_TARGETS host)
  endif ()
  get_filename_component(scene "${ARG_SCENE}" ABSOLUTE)
  list(LENGTH ARG_TARGETS n_targets)
  add_library(${NAME} INTERFACE)
  set(outputs "")
  foreach (target IN LISTS ARG_TARGETS)
    set(fn ${NAME})
    if (n_targets GREATER 1)
      string(REPLACE "-" "_" suffix "${target}")
      set(fn ${NAME}_${suffix})
    endif ()
    set(dir "${CMAKE_CURRENT_BINARY_DIR}/${NAME}.gjp/${target}")
    add_custom_command(
      OUTPUT "${dir}/${fn}.a" "${dir}/${fn}.h" "${dir}/manifest.json"
      COMMAND "${GJP_COMPILER}" compile "${scene}" -o "${dir}" --name ${fn} --target ${target}
      DEPENDS "${scene}" "${GJP_COMPILER}"
      COMMENT "gjp compile ${ARG_SCENE} (${target}) -> ${fn}"
      VERBATIM)
    list(APPEND outputs "${dir}/${fn}.a" "${dir}/${fn}.h" "${dir}/manifest.json")
    target_link_libraries(${NAME} INTERFACE "${dir}/${fn}.a")
    target_include_directories(${NAME} INTERFACE "${dir}")
    target_compile_definitions(${NAME} INTERFACE ${fn}_MANIFEST="${dir}/manifest.json")
  endforeach ()
  add_custom_target(${NAME}_generate DEPENDS ${outputs})
  add_dependencies(${NAME} ${NAME}_generate)
  target_link_libraries(${NAME} INTERFACE gjp::runtime ${CMAKE_DL_LIBS} pthread)
endfunction()
