# The folders include only the layers beneath them (rules in check_layering.py); the known
# violations are listed with a reason each in allowed.txt, and any other fails the test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering_includes
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/allowed.txt)
add_test(NAME layering_selftest
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layering_test.py)
set_tests_properties(layering_includes layering_selftest PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# The build itself enforces the layering: a library's headers are on the include path of
# what links it alone. build_check.cmake builds a probe linked with dancerl_nn (it compiles)
# and the same probe linked with dancerl_common only (it must fail: gemm.hpp not found).
# Neither is part of `all`; the test builds them in this build tree (one build at a time).
foreach(probe linked unlinked)
  add_executable(layering_${probe}_header EXCLUDE_FROM_ALL include_probe.cpp)
  target_compile_options(layering_${probe}_header PRIVATE ${DANCERL_WARNINGS})
endforeach()
target_link_libraries(layering_linked_header PRIVATE dancerl_nn)
target_link_libraries(layering_unlinked_header PRIVATE dancerl_common)
add_test(NAME layering_build_refuses_unlinked_header
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -P
    ${CMAKE_CURRENT_SOURCE_DIR}/build_check.cmake)
set_tests_properties(layering_build_refuses_unlinked_header PROPERTIES
  RESOURCE_LOCK build_tree TIMEOUT 300)
