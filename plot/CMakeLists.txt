# plot/: line plots of the metrics store's curves, drawn with OpenCV (`dancerl plot`,
# `dancerl policy plot`). Apart from the store, so that the evaluator links no OpenCV.
dancerl_library(dancerl_plot
  SOURCES plot.cpp
  DEPS dancerl_metrics_store opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
