# DDS-Security between real processes: material from deploy/security/make-certs.sh, a
# certified learner and actor, and rogue participants written with the bus API (needs
# openssl; skipped with the reason when it is missing).
dancerl_test(security_tests SOURCES security_test.cpp DEPS dancerl_wire dancerl_bus dancerl_common)
add_dependencies(security_tests dancerl)
