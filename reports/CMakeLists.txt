# Reports: results and leaderboard JSON, Markdown/LaTeX tables, the HTML report and its figures
# (OpenMP: one error-map grid per thread); the whole evaluation run of ssme_eval and the Python
# package (evaluation.h).
ssme_add_library(ssme_reports
  SOURCES evaluation.cc figures.cc html_report.cc leaderboard.cc outputs.cc results_file.cc
          run_comparison.cc statistics_json.cc svg_plot.cc tables.cc terminal_table.cc
  PUBLIC_DEPS ssme_benchmark nlohmann_json::nlohmann_json
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
