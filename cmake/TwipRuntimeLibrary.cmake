# twip_runtime_library(<name> GENERATOR <source> DESIGN <design library>
#                      COMMENT <what the header holds> SOURCES <runtime sources...>)
#
# The firmware-side library twip_<name>_runtime (float, no heap, no
# exceptions, no RTTI) and its generated parameter header
# <name>/generated/runtime_params.h under ${CMAKE_CURRENT_BINARY_DIR}/generated.
# The generator twip_<name>_gen is built from <source> against the design
# library; the header is rewritten whenever the generator relinks (so a
# changed design input and `cmake --build` is all it takes) and its text
# changed. The target twip_<name>_params builds the header alone.
function(twip_runtime_library name)
  cmake_parse_arguments(ARG "" "GENERATOR;DESIGN;COMMENT" "SOURCES" ${ARGN})
  add_executable(twip_${name}_gen ${ARG_GENERATOR})
  target_link_libraries(twip_${name}_gen PRIVATE ${ARG_DESIGN} twip_warnings)
  set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(header ${gen_dir}/${name}/generated/runtime_params.h)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}/${name}/generated
    COMMAND twip_${name}_gen ${header}
    DEPENDS twip_${name}_gen
    COMMENT "Generating ${name}/generated/runtime_params.h (${ARG_COMMENT})"
    VERBATIM)
  add_custom_target(twip_${name}_params DEPENDS ${header})

  add_library(twip_${name}_runtime STATIC ${ARG_SOURCES} ${header})
  add_dependencies(twip_${name}_runtime twip_${name}_params)
  target_include_directories(twip_${name}_runtime PUBLIC ${TWIP_INCLUDES} $<BUILD_INTERFACE:${gen_dir}>)
  # The generated header installs beside the sources (include/twip/<name>/generated/).
  set_property(GLOBAL APPEND PROPERTY TWIP_GENERATED_INCLUDE_DIRS ${gen_dir})
  target_link_libraries(twip_${name}_runtime PRIVATE twip_warnings)
  target_compile_options(twip_${name}_runtime PRIVATE -fno-exceptions -fno-rtti)
endfunction()
