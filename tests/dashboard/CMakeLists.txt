# dashboard/: the page from a database filled through MetricsStore (milliseconds), and the
# served page and the report in headless Chromium (browser_test: seconds; skipped when
# chromium is not installed).
dancerl_test(dashboard_tests SOURCES page_test.cpp fill.cpp
  DEPS dancerl_dashboard dancerl_metrics_store)
dancerl_test(dashboard_browser_tests SOURCES browser_test.cpp fill.cpp harness.cpp
  DEPS dancerl_dashboard dancerl_metrics_store PROPERTIES TIMEOUT 300)
add_dependencies(dashboard_browser_tests dancerl)
dancerl_test(dashboard_live_tests SOURCES live_test.cpp harness.cpp
  DEPS dancerl_dashboard PROPERTIES TIMEOUT 600)
add_dependencies(dashboard_live_tests dancerl)
