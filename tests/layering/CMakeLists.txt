# The folders include only the layers beneath them (rules in check_layering.py); the known
# violations are listed with a reason each in allowed.txt, and any other fails the test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering_includes
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/allowed.txt)
add_test(NAME layering_selftest
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layering_test.py)
set_tests_properties(layering_includes layering_selftest PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
