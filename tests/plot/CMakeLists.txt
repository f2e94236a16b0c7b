# plot/: tick choice, image size, lines where the data say (milliseconds).
dancerl_test(plot_tests SOURCES plot_test.cpp DEPS dancerl_plot)
