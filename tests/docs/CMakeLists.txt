# Every relative link (and #anchor) of every Markdown file in the repository resolves;
# a dead one fails with its FILE:LINE. The self-test checks the checker on a tree of its own.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_links
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs_links_selftest
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_links_test.py)
set_tests_properties(docs_links docs_links_selftest PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
