# One helper per kind of target. Our own code is built with warnings as errors;
# generated code (idl/) gets its own, quieter target.

# -Wmissing-field-initializers is off: designated initializers that rely on the
# struct's defaults (Options{.domain = 3}) are the house style for config structs.
# -Wrestrict is off: GCC 12 reports false positives inside libstdc++'s std::string at -O2
# (GCC bug 105329).
set(DANCERL_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wno-missing-field-initializers
    -Wno-restrict)

# A Release build compiles the tests at -O1 and the command-line front end (cli/) at -O2
# instead of -O3, and both with precompiled headers. They spend their run time in the
# libraries, which keep -O3, and they were the build's slowest translation units: GoogleTest,
# CLI11 and nlohmann/json are header-only and were parsed and generated anew in each file.
# A clean build on 2 cores took 1142 s with everything at -O3, 976 s with these levels, and
# 727 s with the precompiled headers as well (the tests' compilation 973 -> 373 CPU s, the
# command files' 368 -> 247). The level can move floating-point results in their last bits
# (GCC contracts a * b + c into one fused multiply-add in C++ from -O2 on, not at -O1), and in
# a test binary an inline function compiled in a test file may stand in for a library's copy:
# the tests compare numbers within tolerances, or runs of the dancerl executable with each
# other, and the executable (-O2 here, the libraries -O3) gives the main job's results to the
# digit.
# At -O1 GCC 12 reports false array bounds and overflows inside libstdc++'s std::string
# concatenation (GCC bugs 105651, 106199), as it does -Wrestrict at -O2.
set(DANCERL_TEST_OPTIMIZATION "$<$<CONFIG:Release>:-O1;-Wno-array-bounds;-Wno-stringop-overflow>")
set(DANCERL_CLI_OPTIMIZATION $<$<CONFIG:Release>:-O2>)

# The precompiled headers hold only outside headers (never the project's own, so that the
# layering of include roots stays what the compiler checks); with -Winvalid-pch and -Werror a
# header that cannot be used is a build error, not a silent slowdown.
set(DANCERL_STD_PCH <algorithm> <cmath> <cstdint> <cstdio> <expected> <filesystem> <fstream>
    <functional> <map> <memory> <optional> <span> <sstream> <string> <string_view> <vector>)
set(DANCERL_TEST_PCH <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> ${DANCERL_STD_PCH} <chrono>
    <set> <thread> <utility>)
set(DANCERL_CLI_PCH <CLI/CLI.hpp> <nlohmann/json.hpp> ${DANCERL_STD_PCH})

# Include paths. No target sees the whole source tree: each library has an include root of
# its own, build/include/<library>/, that holds symbolic links to its folders (or to the
# headers it names), so that "core/nn/gemm.hpp" resolves only in a target that links
# dancerl_nn, directly or through a library that exposes it (DEPS: PUBLIC). Including a
# header of a library the target does not link is "No such file or directory" at build time
# (tests/layering builds such a target and expects that). The roots are made anew at every
# configuration, so a folder that moves leaves no stale link behind (REMOVE_RECURSE removes
# a link, never what it points to).
set(DANCERL_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
file(REMOVE_RECURSE ${DANCERL_INCLUDE_ROOT})

# dancerl_link_into(ROOT PATHS...): ROOT/PATH is a symbolic link to the source tree's PATH,
# for each PATH (a folder or a file, relative to the source tree).
function(dancerl_link_into root)
  foreach(path ${ARGN})
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${path})
      message(FATAL_ERROR "dancerl_link_into: ${path} is not in the source tree")
    endif()
    get_filename_component(parent ${root}/${path} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${path} ${root}/${path} SYMBOLIC)
  endforeach()
endfunction()

# The folders (relative to the source tree) of the sources SOURCES of the current
# CMakeLists.txt's folder, in VAR; generated sources (in the build tree) have none.
function(dancerl_source_folders var)
  set(folders)
  foreach(source ${ARGN})
    get_filename_component(path ${source} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    cmake_path(IS_PREFIX PROJECT_BINARY_DIR ${path} NORMALIZE generated)
    cmake_path(IS_PREFIX PROJECT_SOURCE_DIR ${path} NORMALIZE ours)
    if(ours AND NOT generated)
      get_filename_component(folder ${path} DIRECTORY)
      file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${folder})
      list(APPEND folders ${folder})
    endif()
  endforeach()
  list(REMOVE_DUPLICATES folders)
  set(${var} ${folders} PARENT_SCOPE)
endfunction()

# The paths PATHS of the current CMakeLists.txt's folder relative to the source tree, in VAR.
function(dancerl_here var)
  file(RELATIVE_PATH here ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  list(TRANSFORM ARGN PREPEND ${here}/ OUTPUT_VARIABLE paths)
  set(${var} ${paths} PARENT_SCOPE)
endfunction()

# dancerl_library(NAME SOURCES ... [HEADERS ...] [DEPS ...] [PRIVATE_DEPS ...]): DEPS are
# what the library's headers expose (linked PUBLIC: a user of the library gets them too),
# PRIVATE_DEPS what only its sources use (a user links them, being static, but does not
# compile against them). Its include root links the folders of its sources, or, with
# HEADERS (relative to the current folder), those headers alone: when a folder holds more
# than one library, the ones beneath the others name their headers.
function(dancerl_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;HEADERS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  if(ARG_HEADERS)
    dancerl_here(exposed ${ARG_HEADERS})
  else()
    dancerl_source_folders(exposed ${ARG_SOURCES})
  endif()
  dancerl_link_into(${DANCERL_INCLUDE_ROOT}/${name} ${exposed})
  target_include_directories(${name} PUBLIC ${DANCERL_INCLUDE_ROOT}/${name})
  target_compile_options(${name} PRIVATE ${DANCERL_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  if(ARG_PRIVATE_DEPS)
    target_link_libraries(${name} PRIVATE ${ARG_PRIVATE_DEPS})
  endif()
endfunction()

# dancerl_headers(NAME HEADERS ... [DEPS ...]): a header-only library (INTERFACE): the
# headers HEADERS of the current folder on the include path of what links it, with DEPS.
# For a header that a lower layer fills without linking the folder's library.
function(dancerl_headers name)
  cmake_parse_arguments(ARG "" "" "HEADERS;DEPS" ${ARGN})
  add_library(${name} INTERFACE)
  dancerl_here(exposed ${ARG_HEADERS})
  dancerl_link_into(${DANCERL_INCLUDE_ROOT}/${name} ${exposed})
  target_include_directories(${name} INTERFACE ${DANCERL_INCLUDE_ROOT}/${name})
  target_link_libraries(${name} INTERFACE ${ARG_DEPS})
endfunction()

# The tests see tests/ (their helpers, "tests/support/...") and the benchmarks bench/ and
# tests/; of the code, only what they link.
dancerl_link_into(${DANCERL_INCLUDE_ROOT}/dancerl_tests tests)
dancerl_link_into(${DANCERL_INCLUDE_ROOT}/dancerl_benches bench tests)

# The tests' flags, for every test and for the target that holds their precompiled header.
function(dancerl_test_flags name)
  target_include_directories(${name} PRIVATE ${DANCERL_INCLUDE_ROOT}/dancerl_tests)
  target_compile_options(${name} PRIVATE ${DANCERL_WARNINGS} ${DANCERL_TEST_OPTIMIZATION})
  target_compile_definitions(${name} PRIVATE
    DANCERL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DANCERL_BINARY_DIR="${PROJECT_BINARY_DIR}"
    DANCERL_EXE="$<TARGET_FILE:dancerl>")
endfunction()

# dancerl_test(NAME SOURCES ... [DEPS ...] [PROPERTIES ...]): one GoogleTest binary
# registered with ctest; PROPERTIES (e.g. LABELS cluster TIMEOUT 120) go to every test of it.
# Tests are discovered when ctest runs, so building never executes a test binary. Every test
# reuses one precompiled header, built once by dancerl_test_pch (an empty library with the
# tests' flags).
function(dancerl_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PROPERTIES" ${ARGN})
  if(NOT TARGET dancerl_test_pch)
    file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/dancerl_test_pch.cpp CONTENT "")
    add_library(dancerl_test_pch STATIC ${PROJECT_BINARY_DIR}/dancerl_test_pch.cpp)
    dancerl_test_flags(dancerl_test_pch)
    target_link_libraries(dancerl_test_pch PRIVATE GTest::gtest Eigen3::Eigen)
    target_precompile_headers(dancerl_test_pch PRIVATE ${DANCERL_TEST_PCH})
  endif()
  add_executable(${name} ${ARG_SOURCES})
  dancerl_test_flags(${name})
  target_precompile_headers(${name} REUSE_FROM dancerl_test_pch)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 30 TEST_PREFIX "${name}."
    PROPERTIES ENVIRONMENT "DANCERL_EXE=$<TARGET_FILE:dancerl>" ${ARG_PROPERTIES})
endfunction()

# dancerl_bench(NAME SOURCES ... [DEPS ...]): a benchmark binary, never run by ctest.
function(dancerl_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${DANCERL_INCLUDE_ROOT}/dancerl_benches)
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
