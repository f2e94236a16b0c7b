# actor/: the actor role (sample -> score -> publish); see actor.hpp.
dancerl_library(dancerl_actor
  SOURCES actor.cpp intake.cpp peers.cpp task_choice.cpp policy_actor.cpp
  DEPS dancerl_policy_wire dancerl_policy dancerl_wire dancerl_bus dancerl_physics dancerl_diffusion dancerl_motion)
