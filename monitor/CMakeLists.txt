# monitor/: `dancerl monitor` and `dancerl topics`. The snapshot (what is shown) is computed
# without DDS (snapshot.hpp) from what the listener (listener.hpp) receives.
dancerl_library(dancerl_monitor
  SOURCES snapshot.cpp view.cpp topics.cpp listener.cpp
  DEPS dancerl_policy_wire dancerl_wire dancerl_bus nlohmann_json::nlohmann_json)
