# Reports: results and leaderboard JSON, Markdown/LaTeX tables, the HTML report.
ssme_add_module(ssme_reports PUBLIC_DEPS ssme_benchmark nlohmann_json::nlohmann_json PRIVATE_DEPS ssme_metrics)
