# `dancerl launch slurm` against a real Slurm of the test's own (munged, slurmctld, slurmd on
# this machine: one node of 2 CPUs, ports and state in a temporary folder). Needs root and
# Debian's slurm-wlm and munge (deploy/install-deps.sh); skips with the reason otherwise. Both
# jobs: the fine-tuning (slurm_test.cpp) and the imitation policy's training (slurm_policy_test.cpp).
dancerl_test(slurm_tests
  SOURCES slurm_cluster.cpp slurm_jobs.cpp slurm_test.cpp slurm_policy_test.cpp
  DEPS dancerl_metrics_store dancerl_common nlohmann_json::nlohmann_json
  PROPERTIES LABELS slurm TIMEOUT 300 RUN_SERIAL TRUE)
add_dependencies(slurm_tests dancerl)
