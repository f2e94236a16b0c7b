# actor/: which task an actor takes next, given the tasks the other actors announced.
dancerl_test(actor_tests SOURCES task_choice_test.cpp DEPS dancerl_actor)
