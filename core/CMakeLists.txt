dancerl_library(dancerl_common
  SOURCES common/checksum.cpp common/binary_io.cpp common/progress.cpp
  DEPS ZLIB::ZLIB Threads::Threads)

# Each folder of core/ adds its own library in its CMakeLists.txt.
foreach(dir motion music nn diffusion physics metrics render control policy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
