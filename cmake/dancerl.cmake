# One helper per kind of target. Our own code is built with warnings as errors;
# generated code (idl/) gets its own, quieter target.

# -Wmissing-field-initializers is off: designated initializers that rely on the
# struct's defaults (Options{.domain = 3}) are the house style for config structs.
# -Wrestrict is off: GCC 12 reports false positives inside libstdc++'s std::string at -O2
# (GCC bug 105329).
set(DANCERL_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wno-missing-field-initializers
    -Wno-restrict)

# dancerl_library(NAME SOURCES ... [DEPS ...] [PRIVATE_DEPS ...]): DEPS are what the
# library's headers expose (linked PUBLIC: a user of the library gets them too),
# PRIVATE_DEPS what only its sources use (a user links them, being static, but does not
# compile against them).
function(dancerl_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${DANCERL_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  if(ARG_PRIVATE_DEPS)
    target_link_libraries(${name} PRIVATE ${ARG_PRIVATE_DEPS})
  endif()
endfunction()

# dancerl_test(NAME SOURCES ... [DEPS ...] [PROPERTIES ...]): one GoogleTest binary
# registered with ctest; PROPERTIES (e.g. LABELS cluster TIMEOUT 120) go to every test of it.
# Tests are discovered when ctest runs, so building never executes a test binary.
function(dancerl_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${DANCERL_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DANCERL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DANCERL_BINARY_DIR="${PROJECT_BINARY_DIR}"
    DANCERL_EXE="$<TARGET_FILE:dancerl>")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 30 TEST_PREFIX "${name}."
    PROPERTIES ENVIRONMENT "DANCERL_EXE=$<TARGET_FILE:dancerl>" ${ARG_PROPERTIES})
endfunction()

# dancerl_bench(NAME SOURCES ... [DEPS ...]): a benchmark binary, never run by ctest.
function(dancerl_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${DANCERL_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
endfunction()

# dancerl_forbid_links(TARGET FORBIDDEN...): the configuration fails when one of FORBIDDEN is
# in TARGET's link closure: its libraries, theirs, and so on, PUBLIC and PRIVATE alike (a
# static library's private libraries are linked into whatever links it). Call it once every
# target of the closure is defined (from tests/).
function(dancerl_forbid_links target)
  set(seen)
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue t)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" t "${t}")
    if(t IN_LIST seen OR t MATCHES "^\\$<")
      continue()
    endif()
    list(APPEND seen ${t})
    if(t IN_LIST ARGN)
      message(FATAL_ERROR "${target} must not link ${t} (it is in its link closure)")
    endif()
    if(NOT TARGET ${t})
      continue()
    endif()
    get_target_property(aliased ${t} ALIASED_TARGET)
    if(aliased)
      list(APPEND queue ${aliased})
      continue()
    endif()
    foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(libs ${t} ${property})
      if(libs)
        list(APPEND queue ${libs})
      endif()
    endforeach()
  endwhile()
endfunction()
