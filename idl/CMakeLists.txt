# punctual::idl: the wire types, generated from Punctual.idl by fastddsgen at build time
# into the build tree (never committed). Editing the IDL regenerates and rebuilds.
find_program(PUNCTUAL_FASTDDSGEN fastddsgen REQUIRED)

set(punctual_idl_file ${CMAKE_CURRENT_SOURCE_DIR}/Punctual.idl)
set(punctual_idl_gen_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(punctual_idl_gen_dir ${punctual_idl_gen_root}/punctual/idl)
set(punctual_idl_outputs
  ${punctual_idl_gen_dir}/Punctual.cxx
  ${punctual_idl_gen_dir}/Punctual.h
  ${punctual_idl_gen_dir}/PunctualPubSubTypes.cxx
  ${punctual_idl_gen_dir}/PunctualPubSubTypes.h
)

add_custom_command(
  OUTPUT ${punctual_idl_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${punctual_idl_gen_dir}
  COMMAND ${PUNCTUAL_FASTDDSGEN} -replace -d ${punctual_idl_gen_dir} ${punctual_idl_file}
  DEPENDS ${punctual_idl_file} ${PUNCTUAL_FASTDDSGEN}
  COMMENT "fastddsgen: generating C++ types from Punctual.idl"
  VERBATIM
)

# Generated code: compiled without our warning flags; consumers see the headers as SYSTEM
# headers so their own -Werror builds are not broken by it.
add_library(punctual_idl
  ${punctual_idl_gen_dir}/Punctual.cxx
  ${punctual_idl_gen_dir}/PunctualPubSubTypes.cxx
)
add_library(punctual::idl ALIAS punctual_idl)
target_include_directories(punctual_idl SYSTEM PUBLIC ${punctual_idl_gen_root})
target_compile_features(punctual_idl PUBLIC cxx_std_17)
target_link_libraries(punctual_idl PUBLIC fastcdr fastrtps)
set_target_properties(punctual_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The IDL file, for other generators (Cyclone idlc in tests/dds).
set(PUNCTUAL_IDL_FILE ${punctual_idl_file} CACHE INTERNAL "Punctual IDL file")
