# dashboard/: `dancerl dashboard` (a read-only local web page of the metrics database and,
# with a DDS domain, of the live participants) and `dancerl report` (the same page as one
# file). HTTP by cpp-httplib (Debian's libcpp-httplib-dev); plots are inline SVG.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
dancerl_library(dancerl_dashboard
  SOURCES data.cpp svg.cpp page.cpp server.cpp
  DEPS dancerl_metrics_store dancerl_monitor dancerl_common PkgConfig::HTTPLIB Threads::Threads)
