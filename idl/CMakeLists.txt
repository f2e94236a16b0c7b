# The wire contract: every idl/*.idl is compiled by fastddsgen at build time into the
# build folder (never committed) and linked into dancerl_idl. Generated code gets no
# -Werror; our bus code on top of it does.
find_program(FASTDDSGEN fastddsgen REQUIRED)

file(GLOB DANCERL_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
set(gen_sources)
foreach(idl ${DANCERL_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  set(outs ${gen_dir}/${stem}.h ${gen_dir}/${stem}.cxx
           ${gen_dir}/${stem}PubSubTypes.h ${gen_dir}/${stem}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
    COMMAND ${FASTDDSGEN} -replace -cs -d ${gen_dir} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${stem}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${stem}.cxx ${gen_dir}/${stem}PubSubTypes.cxx)
endforeach()

add_library(dancerl_idl_types STATIC ${gen_sources})
target_include_directories(dancerl_idl_types SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(dancerl_idl_types PUBLIC fastcdr fastrtps)
target_compile_options(dancerl_idl_types PRIVATE -w)

# The QoS profiles are built into the binary, so a copied binary needs nothing else.
set(profiles_xml ${PROJECT_SOURCE_DIR}/deploy/fastdds/profiles.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${profiles_xml})
file(READ ${profiles_xml} DANCERL_PROFILES_XML)
configure_file(bus/embedded_profiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cpp @ONLY)

# bus/security.cpp checks the DDS-Security files with OpenSSL (libssl-dev comes with libfastrtps-dev).
find_package(OpenSSL REQUIRED)
dancerl_library(dancerl_bus
  SOURCES bus/bus.cpp bus/security.cpp bus/shm_cleanup.cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cpp
  DEPS dancerl_idl_types dancerl_common OpenSSL::Crypto)

# Between the messages and the core types: checksums, conversions, receivers' checks.
dancerl_library(dancerl_wire SOURCES wire/wire.cpp HEADERS wire/wire.hpp DEPS dancerl_idl_types dancerl_diffusion dancerl_common
  PRIVATE_DEPS dancerl_music)

# The policy job's messages and core/policy's types.
dancerl_library(dancerl_policy_wire SOURCES wire/policy_wire.cpp DEPS dancerl_wire dancerl_policy)
