# cmake -DBUILD_DIR=DIR -P build_check.cmake: the build enforces the layering. In the build
# tree DIR, a target that links dancerl_nn includes "core/nn/gemm.hpp"; the same source in a
# target that links dancerl_common alone fails to compile, because that header is not found
# (each library's include root holds its own folders only, cmake/dancerl.cmake).
foreach(target layering_linked_header layering_unlinked_header)
  execute_process(
    COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target ${target}
    RESULT_VARIABLE rc_${target} OUTPUT_VARIABLE out_${target} ERROR_VARIABLE out_${target})
endforeach()
if(NOT rc_layering_linked_header EQUAL 0)
  message(FATAL_ERROR "a target linking dancerl_nn could not include core/nn/gemm.hpp:\n"
                      "${out_layering_linked_header}")
endif()
if(rc_layering_unlinked_header EQUAL 0)
  message(FATAL_ERROR "a target linking dancerl_common alone included core/nn/gemm.hpp")
endif()
if(NOT out_layering_unlinked_header MATCHES
   "core/nn/gemm.hpp: No such file or directory|'core/nn/gemm.hpp' file not found")
  message(FATAL_ERROR "the unlinked target failed, but not for want of core/nn/gemm.hpp:\n"
                      "${out_layering_unlinked_header}")
endif()
message(STATUS "build_check: core/nn/gemm.hpp is found with dancerl_nn and not without")
