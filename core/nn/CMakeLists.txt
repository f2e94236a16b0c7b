# core/nn: parameters in one flat buffer, layers with forward and backward, Adam.
#
# Large matrix products go to Debian's pthread OpenBLAS (libopenblas-pthread-dev, gemm.hpp)
# limited to 1 thread per call. Not the serial build: Debian builds it without USE_LOCKING,
# so its buffer pool races when two ThreadPool workers call it at once (measured: garbage
# gradients in one run of three). Linked by its full path, so that Debian's alternatives do
# not pick another build at run time; the build tree's RUNPATH names its folder.
set(DANCERL_OPENBLAS_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread")
find_library(DANCERL_OPENBLAS openblas PATHS "${DANCERL_OPENBLAS_DIR}" NO_DEFAULT_PATH)
find_path(DANCERL_OPENBLAS_INCLUDE cblas.h
  PATHS "/usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread" NO_DEFAULT_PATH)
if(NOT DANCERL_OPENBLAS OR NOT DANCERL_OPENBLAS_INCLUDE)
  message(FATAL_ERROR "OpenBLAS (pthread build) not found in ${DANCERL_OPENBLAS_DIR}: "
                      "apt-get install libopenblas-pthread-dev (deploy/install-deps.sh)")
endif()

dancerl_library(dancerl_nn
  SOURCES
    param_layout.cpp thread_pool.cpp gemm.cpp linear.cpp layer_norm.cpp activation.cpp dropout.cpp
    film.cpp rope.cpp attention.cpp transformer.cpp optimizer.cpp
  DEPS dancerl_common Eigen3::Eigen Threads::Threads ${DANCERL_OPENBLAS})
target_include_directories(dancerl_nn PRIVATE "${DANCERL_OPENBLAS_INCLUDE}")
