supervins_module(eval
  SOURCES association.cpp alignment.cpp error_statistics.cpp trajectory_metrics.cpp trajectory_evaluation.cpp
          evaluation_json.cpp svg_plot.cpp html_report.cpp synthetic_drift.cpp two_view_ruler.cpp
          sub_trajectory_errors.cpp html_page.cpp trajectory_plots.cpp comparison_report.cpp
  DEPS supervins::common supervins::io nlohmann_json::nlohmann_json opencv_core opencv_calib3d)
