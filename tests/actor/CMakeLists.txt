# actor/: which task an actor takes next, given the tasks the other actors announced; what it
# makes of the weights, progress and status messages (intake) and of the other actors' heartbeats
# (peers), without a bus.
dancerl_test(actor_tests SOURCES task_choice_test.cpp intake_test.cpp peers_test.cpp DEPS dancerl_actor)
