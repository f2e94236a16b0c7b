# DDS-Security between real processes: material from deploy/security/make-certs.sh, a
# certified learner and actor, and rogue participants written with the bus API (needs
# openssl; skipped with the reason when it is missing). Run alone, as the cluster and Slurm
# tests are: the certified-roles test failed 2 times in 11 runs beside other tests (once no
# weights reached its certified reader in 60 s). Alone it failed once, its iteration record
# missed by a reader that may not have matched the learner yet; it now waits for that match.
dancerl_test(security_tests SOURCES security_test.cpp DEPS dancerl_wire dancerl_bus dancerl_common
  PROPERTIES RUN_SERIAL TRUE)
add_dependencies(security_tests dancerl)
