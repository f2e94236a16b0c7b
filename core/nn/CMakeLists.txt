# core/nn: parameters in one flat buffer, layers with forward and backward, Adam.
#
# Large matrix products go to Debian's serial OpenBLAS (libopenblas-serial-dev, gemm.hpp),
# linked by its full path: the plain -lopenblas would resolve at run time through Debian's
# alternatives to whichever build has the highest priority (the pthread one, whose threads
# would compete with the ThreadPool's). The build tree's RUNPATH then names its folder.
set(DANCERL_OPENBLAS_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial")
find_library(DANCERL_OPENBLAS openblas PATHS "${DANCERL_OPENBLAS_DIR}" NO_DEFAULT_PATH)
find_path(DANCERL_OPENBLAS_INCLUDE cblas.h
  PATHS "/usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial" NO_DEFAULT_PATH)
if(NOT DANCERL_OPENBLAS OR NOT DANCERL_OPENBLAS_INCLUDE)
  message(FATAL_ERROR "serial OpenBLAS not found in ${DANCERL_OPENBLAS_DIR}: "
                      "apt-get install libopenblas-serial-dev (deploy/install-deps.sh)")
endif()

dancerl_library(dancerl_nn
  SOURCES
    param_layout.cpp thread_pool.cpp gemm.cpp linear.cpp layer_norm.cpp activation.cpp dropout.cpp
    film.cpp rope.cpp attention.cpp transformer.cpp optimizer.cpp
  DEPS dancerl_common Eigen3::Eigen Threads::Threads ${DANCERL_OPENBLAS})
target_include_directories(dancerl_nn PRIVATE "${DANCERL_OPENBLAS_INCLUDE}")
