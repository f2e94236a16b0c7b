# Several hosts on one machine: network namespaces joined by veth through a bridge, real
# processes of the dancerl binary over real DDS, faults injected (kill -9, a cut network).
# They need root and `ip netns` and skip with the reason otherwise; each test makes its own
# namespaces (dcl-*), DDS domain (216-223) and files, and removes them even when it fails.
# deploy_test.cpp (profiles, hosts files, systemd units, shared-memory cleanup) needs no root;
# ssh_test.cpp runs `launch cluster` against an sshd of its own (openssh-server).
dancerl_test(cluster_tests
  SOURCES netns.cpp cluster_run.cpp discovery_test.cpp faults_test.cpp deploy_test.cpp ssh_test.cpp
  DEPS dancerl_metrics_store dancerl_bus dancerl_common SQLite::SQLite3
  PROPERTIES LABELS cluster TIMEOUT 150 RUN_SERIAL TRUE)
add_dependencies(cluster_tests dancerl)
