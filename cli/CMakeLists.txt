dancerl_library(dancerl_cli SOURCES command.cpp HEADERS command.hpp DEPS CLI11::CLI11 dancerl_common)
# What `launch local` does with its children, for either job, and the archive's check at the
# end (launch_children.hpp).
dancerl_library(dancerl_launch SOURCES launch_children.cpp HEADERS launch_children.hpp
  DEPS dancerl_cli dancerl_bus dancerl_metrics_store)
# The roles' flags, declared once for their commands and for `launch local` (role_options.hpp).
dancerl_library(dancerl_role_options SOURCES role_options.cpp
  DEPS dancerl_cli dancerl_actor dancerl_learner dancerl_evaluator)

# cli/<topic>_commands.cpp hold every subcommand: of the core libraries (music, motion,
# render, ...) and of the roles (actor, learner, evaluator), which expose plain functions and
# an options struct each; cli/ alone knows CLI11.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_commands.cpp)
add_executable(dancerl main.cpp commands.cpp launch_slurm_script.cpp ${command_sources})
target_compile_options(dancerl PRIVATE ${DANCERL_WARNINGS} ${DANCERL_CLI_OPTIMIZATION})
target_precompile_headers(dancerl PRIVATE ${DANCERL_CLI_PCH})
set_target_properties(dancerl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(dancerl PRIVATE dancerl_cli dancerl_launch dancerl_role_options)
foreach(lib dancerl_motion dancerl_music dancerl_render dancerl_corpus dancerl_synthesis dancerl_interchange dancerl_bus dancerl_wire
            dancerl_physics dancerl_control dancerl_policy dancerl_metrics dancerl_nn dancerl_diffusion
            dancerl_actor dancerl_learner dancerl_evaluator dancerl_storage
            dancerl_metrics_store dancerl_plot dancerl_monitor dancerl_dance dancerl_dashboard)
  if(TARGET ${lib})
    target_link_libraries(dancerl PRIVATE ${lib})
  endif()
endforeach()
